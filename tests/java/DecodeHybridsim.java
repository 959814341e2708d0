// Decodes the hybridsim messages of an LCM log with the generated Java types (the jar
// lcm-spy uses), printing what it read so that the C++ test can compare it with its own
// decoding: proof that the Java and C++ types match.
//   java -cp lcm.jar:hybridsim-lcm.jar:. DecodeHybridsim LOG PREFIX
// Prints one line per frame ("frame SEQ FRAME T RAW0 ADC0 UPD0 F0 DAC0 STATE0"), one per
// run message ("run SEQ STATUS FRAMES_PUBLISHED ZETA_HAT FREQ_RATIO") and "total N M".
import java.io.IOException;

import hybridsim.frame_batch_t;
import hybridsim.frame_t;
import hybridsim.run_t;
import lcm.logging.Log;

public class DecodeHybridsim {
  static String d(double v) { return Double.toString(v); }

  public static void main(String[] args) throws IOException {
    Log log = new Log(args[0], "r");
    String prefix = args.length > 1 ? args[1] : "HYBRIDSIM";
    StringBuilder out = new StringBuilder();
    long frames = 0, runs = 0;
    while (true) {
      Log.Event ev;
      try {
        ev = log.readNext();
      } catch (java.io.EOFException e) {
        break;
      }
      if (ev.channel.equals(prefix + "_FRAME")) {
        frame_t m = new frame_t(ev.data);
        out.append("frame ").append(m.seq).append(' ').append(m.frame).append(' ').append(d(m.t)).append(' ')
            .append(d(m.raw[0])).append(' ').append(d(m.adc[0])).append(' ').append(d(m.updated[0])).append(' ')
            .append(d(m.function_value[0])).append(' ').append(d(m.dac[0])).append(' ').append(d(m.state[0])).append('\n');
        ++frames;
      } else if (ev.channel.equals(prefix + "_FRAMES")) {
        frame_batch_t m = new frame_batch_t(ev.data);
        for (int i = 0; i < m.count; ++i) {
          out.append("frame ").append(m.seq[i]).append(' ').append(m.frame[i]).append(' ').append(d(m.t[i])).append(' ')
              .append(d(m.raw[i][0])).append(' ').append(d(m.adc[i][0])).append(' ').append(d(m.updated[i][0])).append(' ')
              .append(d(m.function_value[i][0])).append(' ').append(d(m.dac[i][0])).append(' ').append(d(m.state[i][0]))
              .append('\n');
          ++frames;
        }
      } else if (ev.channel.equals(prefix + "_RUN")) {
        run_t m = new run_t(ev.data);
        out.append("run ").append(m.seq).append(' ').append(m.status).append(' ').append(m.frames_published).append(' ')
            .append(d(m.zeta_hat)).append(' ').append(d(m.freq_ratio)).append('\n');
        ++runs;
      }
    }
    out.append("total ").append(frames).append(' ').append(runs).append('\n');
    System.out.print(out);
  }
}
