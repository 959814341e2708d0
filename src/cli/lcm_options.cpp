#include "lcm_options.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "hybridsim/spec/errors.hpp"
#include "whole_number.hpp"

namespace hybridsim::cli {

void add_lcm_options(CLI::App& app, LcmOptions& o) {
  const char* g = "LCM telemetry";
  auto* url =
      app.add_option_function<std::string>(
             "--lcm-url,--lcm",
             [&o](const std::string& v) {
               o.url = v;
               o.url_given = true;
             },
             "Publish frames and run messages over LCM at URL (udpm://GROUP:PORT?ttl=N, file://LOG, ...); "
             "default LCM's own (LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0). "
             "On by default in real-time runs; virtual runs publish only when this is given")
          ->group(g)
          ->type_name("URL");
  app.add_flag("--no-lcm", o.no_lcm, "Do not publish over LCM")->group(g)->excludes(url);
  app.add_option("--lcm-channel,--channel", o.channel,
                 "Channel prefix: PREFIX_FRAME, PREFIX_FRAMES, PREFIX_RUN (default HYBRIDSIM)")
      ->group(g)
      ->type_name("PREFIX");
  app.add_option("--publish-every", o.publish_every, "Publish every N-th frame (default 1: all)")
      ->group(g)
      ->type_name("N")
      ->check(whole_number_in(1, std::numeric_limits<int>::max(), "1: every frame"));
  // Bounded before anything is allocated: the publisher holds two batches of frames, and
  // 100000000 took 12.6 GB (issue 26, item 2).
  app.add_option("--lcm-batch", o.batch,
                 "Frames per message; 0 (default): automatic, 1 per message up to 1000 messages/s in real "
                 "time, batches of several above (hybridsim.frame_batch_t), 100 in virtual runs; at most " +
                     std::to_string(kMaxLcmBatch))
      ->group(g)
      ->type_name("N")
      ->check(whole_number_in(0, kMaxLcmBatch, "frames per message, 0: automatic"));
  app.add_option("--lcm-queue", o.queue, "Frames the queue to the publisher thread holds (default 16384)")
      ->group(g)
      ->check(CLI::Range(std::size_t{16}, std::size_t{1} << 24));
}

bool lcm_enabled(const LcmOptions& o, Clock clock) {
  if (o.no_lcm) return false;
  return o.url_given || clock == Clock::Realtime;
}

LcmSettings make_lcm_settings(const LcmOptions& o, Clock clock) {
  LcmSettings s;
  s.url = o.url;
  s.channel_prefix = o.channel;
  s.publish_every = o.publish_every;
  // The flag's check bounds it; a caller that filled LcmOptions itself is held to the same.
  if (o.batch < 0 || o.batch > kMaxLcmBatch)
    throw InputError("--lcm-batch: must be a whole number from 0 to " + std::to_string(kMaxLcmBatch) +
                     " (frames per message, 0: automatic), got '" + std::to_string(o.batch) + "'");
  s.batch = o.batch;
  s.queue_frames = o.queue;
  s.clock = clock;
  s.block_when_full = clock != Clock::Realtime;
  for (char c : o.channel)
    if (static_cast<unsigned char>(c) <= ' ' || c == 127)
      throw InputError("--lcm-channel: '" + o.channel + "' contains a space or control character");
  return s;
}

namespace {

// "st" for 1, 21, ...; "th" for 11-13 and the rest.
const char* ordinal_suffix(long long n) {
  if (n % 100 >= 11 && n % 100 <= 13) return "th";
  switch (n % 10) {
    case 1:
      return "st";
    case 2:
      return "nd";
    case 3:
      return "rd";
    default:
      return "th";
  }
}

}  // namespace

void print_lcm_summary(std::FILE* out, const nlohmann::json& l) {
  if (!l.is_object() || !l.value("enabled", false)) return;
  const auto i = [&](const char* k) { return static_cast<long long>(l.value(k, std::int64_t{0})); };
  const long long every = i("publish_every");
  const std::string which =
      every == 1 ? "every frame" : "every " + std::to_string(every) + ordinal_suffix(every) + " frame";
  std::fprintf(out, "  lcm: %lld frames published to %s on %s in %lld messages (batch %lld, %s)",
               i("frames_published"), l.value("url", std::string()).c_str(),
               l["channels"].value("frame", std::string()).c_str(), i("messages"), i("batch"), which.c_str());
  if (i("frames_dropped")) std::fprintf(out, ", %lld DROPPED (queue full)", i("frames_dropped"));
  if (i("publish_errors")) std::fprintf(out, ", %lld messages FAILED to send", i("publish_errors"));
  std::fprintf(out, "\n");
}

}  // namespace hybridsim::cli
