// The split loop's round trip against bare LCM (docs/hil.md, README): in one run, alternated,
//  - a bare LCM ping-pong between two processes, the messages the sizes of this loop's
//    adc_t and dac_t, on the same transport;
//  - `hybridsim plant --clock virtual` (lock-step: each frame's adc_t out, its dac_t back,
//    as a ping-pong does) against `hybridsim digital`: the plant's ADC-sent-to-DAC-in times;
// then the shortest frame at which the real-time split loop keeps overruns under 0.1%.
// udpm only inside a private network namespace: run it under tools/netns-run.
//   tools/netns-run build/release/tests/bench/bench_hil [ROUNDS] [--pin]
// --pin: each side on its own CPU (ping: CPU 0, pong: CPU 1; plant: CPU 0, digital: CPU 1),
// as two machines would be; without it the scheduler places all of them.
#include <poll.h>
#include <sched.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>

#include "hybridsim/adc_t.hpp"
#include "hybridsim/dac_t.hpp"

namespace {

const std::string kUrl = "udpm://239.255.76.78:7678?ttl=0";
const std::string kLoop = "--frame 1ms --duration 3s";
constexpr int kFrames = 3000;
bool g_pin = false;

/// Pins the calling process to `cpu`, or lets it run anywhere (cpu < 0).
void pin(int cpu) {
  cpu_set_t cs;
  CPU_ZERO(&cs);
  if (cpu >= 0) {
    CPU_SET(static_cast<unsigned>(cpu), &cs);
  } else {
    for (int c = 0; c < CPU_SETSIZE; ++c) CPU_SET(static_cast<unsigned>(c), &cs);
  }
  sched_setaffinity(0, sizeof cs, &cs);
}

std::int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

struct Stats {
  double p50, p99, max;
};
Stats stats_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v[std::min(v.size() - 1, static_cast<std::size_t>(p * v.size()))]; };
  return {q(0.5), q(0.99), v.back()};
}

/// The built-in loop's message sizes: 2 channels; 1 DAC, 2 table inputs, 1 function value.
int adc_size() {
  hybridsim::adc_t m{};
  m.nchannels = 2;
  m.raw.resize(2);
  m.words.resize(2);
  return m.getEncodedSize();
}
int dac_size() {
  hybridsim::dac_t m{};
  m.nvalues = 1, m.nupdated = 2, m.nfunctions = 1;
  m.values.resize(1), m.updated.resize(2), m.function_value.resize(1);
  return m.getEncodedSize();
}

bool wait_readable(lcm::LCM& l, int ms) {
  pollfd p{l.getFileno(), POLLIN, 0};
  return poll(&p, 1, ms) > 0;
}

/// Bare LCM: this process publishes PING (adc_t-sized), a forked one answers PONG
/// (dac_t-sized) from its handler; n round trips timed here.
Stats ping_pong(int n) {
  const pid_t child = fork();
  if (child == 0) {
    if (g_pin) pin(1);
    lcm::LCM l(kUrl);
    std::vector<char> pong(static_cast<std::size_t>(dac_size()));
    struct Echo {
      lcm::LCM* l;
      std::vector<char>* pong;
      bool done = false;
      void on(const lcm::ReceiveBuffer* rb, const std::string&) {
        if (rb->data_size == 1) done = true;
        l->publish("PONG", pong->data(), static_cast<unsigned>(pong->size()));
      }
    } e{&l, &pong};
    // subscribeFunction: LCM's pointer-to-member subscribe trips GCC 12's -fsanitize=vptr.
    l.subscribeFunction(
        "PING", +[](const lcm::ReceiveBuffer* rb, const std::string& ch, Echo* self) { self->on(rb, ch); },
        &e);
    while (!e.done)
      if (wait_readable(l, 1000)) l.handle();
    _exit(0);
  }
  if (g_pin) pin(0);
  lcm::LCM l(kUrl);
  bool got = false;
  struct Catch {
    bool* got;
    void on(const lcm::ReceiveBuffer*, const std::string&) { *got = true; }
  } c{&got};
  l.subscribeFunction(
      "PONG", +[](const lcm::ReceiveBuffer* rb, const std::string& ch, Catch* self) { self->on(rb, ch); },
      &c);
  std::vector<char> ping(static_cast<std::size_t>(adc_size()));
  std::vector<double> rtt;
  for (int i = -200; i < n; ++i) {  // the first 200: the peer subscribing, warm-up
    got = false;
    const std::int64_t t0 = now_ns();
    l.publish("PING", ping.data(), static_cast<unsigned>(ping.size()));
    while (!got && wait_readable(l, i < 0 ? 20 : 1000)) l.handle();
    if (got && i >= 0) rtt.push_back(static_cast<double>(now_ns() - t0) * 1e-3);
  }
  char end = 0;
  for (int i = 0; i < 5; ++i) l.publish("PING", &end, 1);
  waitpid(child, nullptr, 0);
  if (g_pin) pin(-1);  // the split runs' processes inherit this process's affinity
  return stats_of(rtt);
}

std::string slurp(const std::string& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// hybridsim digital + hybridsim plant with `plant_flags`; the plant's summary JSON.
nlohmann::json split_run(const std::string& loop, const std::string& plant_flags) {
  const std::string j = "/tmp/bench_hil_plant.json";
  const std::string digital = std::string(g_pin ? "taskset -c 1 " : "") + HYBRIDSIM_CLI;
  const std::string plant = std::string(g_pin ? "taskset -c 0 " : "") + HYBRIDSIM_CLI;
  const std::string cmd = digital + " digital " + loop + " --lcm '" + kUrl + "' -q & " + plant + " plant " +
                          loop + " --lcm '" + kUrl + "' " + plant_flags + " --json " + j + " -q; wait";
  if (std::system(cmd.c_str()) != 0) return nullptr;
  return nlohmann::json::parse(slurp(j));
}

}  // namespace

// True when this process's network namespace has no interface but the loopback (as
// netns-run makes it): udpm traffic cannot leave it then. /proc/net/dev lists the
// interfaces of the reader's own namespace.
bool in_private_netns() {
  std::ifstream dev("/proc/net/dev");
  if (!dev) return false;
  std::string line;
  int n = 0;
  for (; std::getline(dev, line); ++n) {
    if (n < 2) continue;  // two header lines
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const auto first = line.find_first_not_of(' ');
    if (line.substr(first, colon - first) != "lo") return false;
  }
  return n > 2;
}

int main(int argc, char** argv) {
  if (!in_private_netns()) {
    std::fprintf(stderr,
                 "bench_hil: refusing to run on the host's network (it sends LCM udpm multicast); "
                 "run it in a private namespace: netns-run build/release/tests/bench/bench_hil\n");
    return 2;
  }
  int rounds = 3;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--pin")
      g_pin = true;
    else
      rounds = std::max(1, std::atoi(argv[i]));
  }
  std::printf("bench_hil: adc_t %d bytes, dac_t %d bytes, %s, %d round trips per run, %s\n", adc_size(),
              dac_size(), kUrl.c_str(), kFrames, g_pin ? "each side pinned to its own CPU" : "unpinned");
  std::printf("%-34s %10s %10s %10s   (us)\n", "", "p50", "p99", "max");
  std::vector<double> bare50, plant50, bare99, plant99;
  for (int r = 0; r < rounds; ++r) {
    const Stats b = ping_pong(kFrames);
    std::printf("%-34s %10.1f %10.1f %10.1f\n", "bare LCM ping-pong", b.p50, b.p99, b.max);
    const auto j = split_run(kLoop, "--clock virtual");
    if (j.is_null()) {
      std::fprintf(stderr, "bench_hil: the split run failed (run me under netns-run)\n");
      return 1;
    }
    const auto& d = j["link"]["sample_to_dac_us"];
    std::printf("%-34s %10.1f %10.1f %10.1f\n", "plant ADC out -> DAC in (lock-step)", d["p50"].get<double>(),
                d["p99"].get<double>(), d["max"].get<double>());
    bare50.push_back(b.p50), bare99.push_back(b.p99);
    plant50.push_back(d["p50"]), plant99.push_back(d["p99"]);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::printf("ratio plant / bare, medians over %d rounds: p50 %.2f, p99 %.2f\n", rounds,
              median(plant50) / median(bare50), median(plant99) / median(bare99));

  // The shortest frame of the real-time split loop with < 0.1% overruns (3 s each), beside
  // the same loop in one process (`run`), which shows what the split itself costs.
  auto line = [](const char* what, const char* frame, const nlohmann::json& t, const nlohmann::json& d) {
    const double frames = t["frames"], over = t["overruns"];
    std::printf(
        "%-10s frame %-6s %5.0f frames, %4.0f overruns (%.3f%%), sample->DAC p50 %4.0f p99 %4.0f max %5.0f "
        "us%s\n",
        what, frame, frames, over, 100 * over / frames, d["p50"].get<double>(), d["p99"].get<double>(),
        d["max"].get<double>(), over / frames < 1e-3 ? "  < 0.1%" : "");
  };
  std::printf(
      "real time, 3 s a run (split: plant + digital over LCM; in-process: hybridsim run --no-lcm):\n");
  for (const char* frame : {"20ms", "10ms", "4ms", "2ms", "1ms", "500us"}) {
    const std::string loop = std::string("--frame ") + frame + " --duration 3s";
    const auto j = split_run(loop, "");
    if (j.is_null()) break;
    line("split", frame, j["timing"], j["link"]["sample_to_dac_us"]);
    const std::string jr = "/tmp/bench_hil_run.json";
    if (std::system((std::string(HYBRIDSIM_CLI) + " run " + loop + " --no-lcm -q --json " + jr).c_str()) != 0)
      break;
    const auto r = nlohmann::json::parse(slurp(jr));
    line("in-process", frame, r["timing"], r["timing"]["sample_to_dac_us"]);
  }
  return 0;
}
