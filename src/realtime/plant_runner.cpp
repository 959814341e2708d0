#include "hybridsim/realtime/plant_runner.hpp"

#include "handoff.hpp"
#include "hybridsim/spec/errors.hpp"
#include "link_thread.hpp"
#include "thread_runner.hpp"

namespace hybridsim {

using namespace rt;

PlantResult run_plant(Emulator& em, FrameSink* sink, DigitalLink& link, const RealtimeOptions& rt,
                      const PlantOptions& po) {
  if (rt.sample_at != RealtimeOptions::SampleAt::Frame)
    throw InputError("--sample-at: the plant samples at the frame clock (wake is not offered)");
  if (!(po.link_timeout_s > 0)) throw InputError("--link-timeout: must be > 0");
  Shared sh(rt, em);
  sh.arrival_mode = po.dac_apply == PlantOptions::DacApply::Arrival;
  sh.lockstep = po.lockstep;
  if (sh.lockstep && sh.arrival_mode)
    throw InputError(
        "--dac-apply: arrival needs the real-time clock (a lock-step plant has no arrival times)");
  prepare_shared(sh);
  LinkThread thread(sh, sink, link, po);
  PlantResult r;
  r.stats = run_threads(sh, [&thread] { thread.run(); });
  r.link = thread.report();
  return r;
}

}  // namespace hybridsim
