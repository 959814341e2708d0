// A digital computer for `hybridsim plant`, written against LCM alone: the generated
// hybridsim types (lcm-gen --cpp ../../lcm/*.lcm) and liblcm, no hybridsim library.
// It implements the paper's function for the built-in loop, F(x, xdot) = a^2 x + 2 zeta a xdot
// (the plant's loop: x'' = -F), from the ADC words, and sends it back as the DAC word.
//
//   lcm-gen --cpp --cpp-hpath gen ../../lcm/*.lcm
//   g++ -std=c++17 -O2 -I gen digital_computer.cpp $(pkg-config --cflags --libs lcm) -o digital_computer
//   ./digital_computer [--a RAD_PER_S] [--zeta Z] [--lcm URL] [--channel PREFIX]
//
// It answers any plant (it takes the loop digest from the plant's hello), so run the plant
// with the matching loop: `hybridsim plant --freq F --zeta Z` and no DAC quantization.
#include <poll.h>
#include <signal.h>
#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "hybridsim/adc_t.hpp"
#include "hybridsim/dac_t.hpp"
#include "hybridsim/hil_run_t.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

struct Computer {
  lcm::LCM* lcm;
  std::string dac_channel;
  double a = 2 * M_PI, zeta = 0.2;
  std::string digest;    // the plant's, from its hello
  bool started = false;  // an adc_t arrived: no more hellos
  bool ended = false;    // the plant's end of run
  std::int64_t expected = 0, slips = 0, sequence = 0, frames = 0, last_heard = 0;

  void on_hil(const lcm::ReceiveBuffer*, const std::string&, const hybridsim::hil_run_t* m) {
    if (m->role != "plant") return;
    last_heard = now_ns();
    if (digest.empty()) digest = m->digest;
    if (m->status == "end") ended = true;
  }

  void on_adc(const lcm::ReceiveBuffer*, const std::string&, const hybridsim::adc_t* m) {
    const std::int64_t got = now_ns();
    last_heard = got;
    started = true;
    if (m->sequence < expected || m->nchannels != 2) return;  // a duplicate, or not this loop
    slips += m->sequence - expected;                          // datagrams that never came
    expected = m->sequence + 1;
    const double x = m->words[0], xdot = m->words[1];
    hybridsim::dac_t d{};
    d.sequence = sequence++;
    d.frame = m->frame;
    d.sample_ns = m->sample_ns;
    d.slips = slips;
    d.nvalues = 1;
    d.values = {a * a * x + 2 * zeta * a * xdot};
    d.nupdated = 0;
    d.nfunctions = 0;
    d.compute_ns = now_ns() - got;
    lcm->publish(dac_channel, &d);
    ++frames;
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string url, prefix = "HYBRIDSIM";
  Computer c;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--a")
      c.a = std::atof(v.c_str());
    else if (k == "--zeta")
      c.zeta = std::atof(v.c_str());
    else if (k == "--lcm")
      url = v;
    else if (k == "--channel")
      prefix = v;
    else {
      std::fprintf(stderr, "digital_computer: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  if ((argc - 1) % 2) {
    std::fprintf(stderr, "digital_computer: %s needs a value\n", argv[argc - 1]);
    return 2;
  }
  lcm::LCM lcm(url);
  if (!lcm.good()) {
    std::fprintf(stderr, "digital_computer: LCM could not open '%s'\n", url.c_str());
    return 2;
  }
  c.lcm = &lcm;
  c.dac_channel = prefix + "_DAC";
  // subscribeFunction with a plain function, rather than subscribe(channel, &Computer::on_adc,
  // &c): the same, but a build with GCC 12's -fsanitize=undefined crashes in LCM's call
  // through a pointer to member function (its vptr check is miscompiled).
  lcm.subscribeFunction(
      prefix + "_ADC",
      +[](const lcm::ReceiveBuffer* rb, const std::string& ch, const hybridsim::adc_t* m, Computer* self) {
        self->on_adc(rb, ch, m);
      },
      &c);
  lcm.subscribeFunction(
      prefix + "_HIL",
      +[](const lcm::ReceiveBuffer* rb, const std::string& ch, const hybridsim::hil_run_t* m,
          Computer* self) { self->on_hil(rb, ch, m); },
      &c);
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);

  const std::int64_t silence = 2000000000;  // the plant is lost after 2 s without a message
  c.last_heard = now_ns();
  std::int64_t next_hello = 0;
  bool heard = false;
  while (!g_stop && !c.ended) {
    const std::int64_t now = now_ns();
    if (!c.digest.empty()) heard = true;
    if (now - c.last_heard > (heard ? silence : 30 * silence)) {
      std::fprintf(stderr, "digital_computer: the plant went silent after %lld frames\n",
                   static_cast<long long>(c.frames));
      return 1;
    }
    if (!c.started && !c.digest.empty() && now >= next_hello) {
      hybridsim::hil_run_t h{};
      h.role = "digital";
      h.status = "hello";
      h.digest = c.digest;
      h.loop = "example-cpp";
      lcm.publish(prefix + "_HIL", &h);
      next_hello = now + 100000000;
    }
    pollfd p{lcm.getFileno(), POLLIN, 0};
    if (poll(&p, 1, 100) > 0) lcm.handle();  // blocked, never spinning
  }
  std::printf("digital_computer: %lld frames computed, %lld ADC messages lost\n",
              static_cast<long long>(c.frames), static_cast<long long>(c.slips));
  return 0;
}
