// `hybridsim digital`: the digital computer of a loop split over LCM, as its own process
// (docs/hil.md).
#include <cstdio>

#include "hil_options.hpp"
#include "hybridsim/hil/lcm_link.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_digest.hpp"
#include "hybridsim/spec/units.hpp"
#include "hybridsim/study/prepared_loop.hpp"
#include "value_types.hpp"

namespace hybridsim::cli {

CLI::App* add_digital_command(CLI::App& app, DigitalCommandOptions& o) {
  CLI::App* c = app.add_subcommand(
      "digital", "Run the digital computer for a `hybridsim plant` in another process (LCM)");
  add_loop_options(*c, o.loop);
  const char* g = "Link";
  c->add_option("--lcm,--lcm-url", o.link.url,
                "LCM URL of the link (default LCM's); the plant gives the same")
      ->group(g)
      ->type_name("URL");
  c->add_option("--channel,--lcm-channel", o.link.channel,
                "Channel prefix: PREFIX_ADC, PREFIX_DAC, PREFIX_HIL (default HYBRIDSIM)")
      ->group(g)
      ->type_name("PREFIX");
  c->add_option("--connect-timeout", o.link.connect_timeout,
                "Give up when no plant has said hello by then (default 60s)")
      ->group(g)
      ->type_name(kDuration);
  c->add_option("--link-timeout", o.link_timeout,
                "Once the plant was heard, no message from it for this long: the plant is lost, exit 1 "
                "(default 2s)")
      ->group(g)
      ->type_name(kDuration);
  c->add_flag("--quiet,-q", o.quiet, "No summary")->group("Output");
  c->footer(
      "Ends at the plant's end of run, on SIGINT/SIGTERM/SIGHUP, or when the plant goes silent for\n"
      "--link-timeout.\n"
      "Examples:\n"
      "  hybridsim digital --frame 10ms --update &  hybridsim plant --frame 10ms --duration 5s --update\n"
      "  hybridsim digital --loop docs/examples/soft-spring.json &  hybridsim plant --loop "
      "docs/examples/soft-spring.json\n"
      "Exit codes: 0 the plant's run ended or a signal stopped it, 1 the plant was lost, 2 bad input or a\n"
      "loop that differs from the plant's.");
  return c;
}

int digital_command(const DigitalCommandOptions& o) {
  // The plant's loop (study/prepared_loop.hpp): a loop with equations at its operating point,
  // so that both sides hold the same loop.
  check_hil_prefix(o.link.channel);
  StopOnSignal signals;  // from the start: the set-up and every wait look at it
  PrepareOptions popt;
  popt.loop_origin = loop_origin(o.loop);
  const LoopSpec spec = prepare(make_spec(o.loop), popt).run;
  DigitalSideOptions d;
  d.url = o.link.url;
  d.prefix = o.link.channel;
  d.silence_timeout_s = parse_duration(o.link_timeout, "--link-timeout");
  d.connect_timeout_s = parse_duration(o.link.connect_timeout, "--connect-timeout");
  d.stop = signals.flag();
  const DigitalSideReport r = run_digital_side(spec, d);
  if (!o.quiet) {
    std::printf(
        "hybridsim digital: loop %s, digest %s: %lld frames computed (last %lld), %lld ADC messages lost\n",
        spec.name.c_str(), loop_digest_hex(spec).c_str(), static_cast<long long>(r.frames_computed),
        static_cast<long long>(r.last_frame), static_cast<long long>(r.slips));
    std::printf("  compute (ADC message in to DAC message out) p50 %.1f  p99 %.1f  max %.1f us\n",
                r.compute_us.p50, r.compute_us.p99, r.compute_us.max);
    const char* why = r.plant_ended
                          ? (r.plant_completed ? "the plant's run ended" : "the plant's run ended early")
                      : r.stopped_by_signal ? "stopped by a signal"
                                            : "the plant was lost";
    std::printf("  ended: %s\n", why);
  }
  if (!r.error.empty()) {
    std::fprintf(stderr, "hybridsim: error: %s\n", r.error.c_str());
    return 1;
  }
  return 0;
}

}  // namespace hybridsim::cli
