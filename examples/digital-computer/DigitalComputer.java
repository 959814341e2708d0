// A digital computer for `hybridsim plant` in Java, on LCM's Java binding (Debian
// liblcm-java) and the generated hybridsim types (hybridsim-lcm.jar, built with hybridsim):
// the paper's function for the built-in loop, F(x, xdot) = a^2 x + 2 zeta a xdot, from the
// ADC words, back as the DAC word.
//
//   CP=/usr/share/java/lcm.jar:build/release/hybridsim-lcm.jar
//   javac -cp $CP -d out examples/digital-computer/DigitalComputer.java
//   java -cp $CP:out DigitalComputer [--a RAD_PER_S] [--zeta Z] [--lcm URL] [--channel PREFIX]
//
// It takes the loop digest from the plant's hello, so run the plant with the matching loop.
import hybridsim.adc_t;
import hybridsim.dac_t;
import hybridsim.hil_run_t;
import java.io.IOException;
import java.util.concurrent.LinkedBlockingQueue;
import java.util.concurrent.TimeUnit;
import lcm.lcm.LCM;
import lcm.lcm.LCMDataInputStream;
import lcm.lcm.LCMSubscriber;

public class DigitalComputer implements LCMSubscriber {
  // LCM calls messageReceived on its own thread; the main loop does the work.
  private final LinkedBlockingQueue<Object> inbox = new LinkedBlockingQueue<>();
  private final String prefix;

  DigitalComputer(String prefix) { this.prefix = prefix; }

  public void messageReceived(LCM lcm, String channel, LCMDataInputStream ins) {
    try {
      if (channel.equals(prefix + "_ADC")) inbox.put(new adc_t(ins));
      else if (channel.equals(prefix + "_HIL")) inbox.put(new hil_run_t(ins));
    } catch (IOException | InterruptedException e) {
      System.err.println("DigitalComputer: " + e);
    }
  }

  public static void main(String[] args) throws Exception {
    double a = 2 * Math.PI, zeta = 0.2;
    String url = null, prefix = "HYBRIDSIM";
    for (int i = 0; i + 1 < args.length; i += 2) {
      switch (args[i]) {
        case "--a": a = Double.parseDouble(args[i + 1]); break;
        case "--zeta": zeta = Double.parseDouble(args[i + 1]); break;
        case "--lcm": url = args[i + 1]; break;
        case "--channel": prefix = args[i + 1]; break;
        default:
          System.err.println("DigitalComputer: unknown option " + args[i]);
          System.exit(2);
      }
    }
    LCM lcm = url == null ? new LCM() : new LCM(url);
    DigitalComputer dc = new DigitalComputer(prefix);
    lcm.subscribe(prefix + "_ADC", dc);
    lcm.subscribe(prefix + "_HIL", dc);

    String digest = null;
    boolean started = false;
    long expected = 0, slips = 0, sequence = 0, frames = 0;
    long lastHeard = System.nanoTime(), nextHello = 0;
    final long silence = 2_000_000_000L;  // the plant is lost after 2 s without a message
    while (true) {
      long now = System.nanoTime();
      if (now - lastHeard > (digest == null ? 30 * silence : silence)) {
        System.err.println("DigitalComputer: the plant went silent after " + frames + " frames");
        System.exit(1);
      }
      if (!started && digest != null && now >= nextHello) {
        hil_run_t h = new hil_run_t();
        h.role = "digital";
        h.status = "hello";
        h.digest = digest;
        h.loop = "example-java";
        h.message = "";
        lcm.publish(prefix + "_HIL", h);
        nextHello = now + 100_000_000L;
      }
      Object m = dc.inbox.poll(100, TimeUnit.MILLISECONDS);  // blocked, never spinning
      if (m == null) continue;
      lastHeard = System.nanoTime();
      if (m instanceof hil_run_t) {
        hil_run_t h = (hil_run_t) m;
        if (!h.role.equals("plant")) continue;
        if (digest == null) digest = h.digest;
        if (h.status.equals("end")) break;
        continue;
      }
      adc_t adc = (adc_t) m;
      started = true;
      if (adc.sequence < expected || adc.nchannels != 2) continue;
      slips += adc.sequence - expected;
      expected = adc.sequence + 1;
      dac_t d = new dac_t();
      d.sequence = sequence++;
      d.frame = adc.frame;
      d.sample_ns = adc.sample_ns;
      d.slips = slips;
      d.nvalues = 1;
      d.values = new double[] {a * a * adc.words[0] + 2 * zeta * a * adc.words[1]};
      d.nupdated = 0;
      d.updated = new double[0];
      d.nfunctions = 0;
      d.function_value = new double[0];
      d.compute_ns = System.nanoTime() - lastHeard;
      lcm.publish(prefix + "_DAC", d);
      ++frames;
    }
    System.out.println("DigitalComputer: " + frames + " frames computed, " + slips + " ADC messages lost");
    lcm.close();
    System.exit(0);
  }
}
