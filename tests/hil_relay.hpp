#pragma once
// A lossy, delaying LCM link for the hardware-in-the-loop tests, where the kernel has no
// netem (tc qdisc netem: "Specified qdisc kind is unknown" on this VM): the plant on URL A,
// the digital computer on URL B, and this relay between them forwarding PREFIX_ADC and the
// plant's PREFIX_HIL from A to B, PREFIX_DAC and the digital side's PREFIX_HIL from B to A,
// each after delay +- jitter (uniform), dropping ADC and DAC messages with probability
// `loss` (never the hand-shake and the end of run).
#include <poll.h>
#include <time.h>

#include <atomic>
#include <cstdint>
#include <cstring>
#include <queue>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>

namespace hiltest {

class Relay {
 public:
  struct Settings {
    std::string url_a, url_b, prefix = "HYBRIDSIM";
    double loss = 0, delay_s = 0, jitter_s = 0;
    unsigned seed = 1;
  };
  explicit Relay(const Settings& s) : s_(s), a_(s.url_a), b_(s.url_b), rng_(s.seed) {
    a_.subscribeFunction(s.prefix + "_ADC", &Relay::on_a_adc, this);
    b_.subscribeFunction(s.prefix + "_DAC", &Relay::on_b_dac, this);
    a_.subscribeFunction(s.prefix + "_HIL", &Relay::on_a_hil, this);
    b_.subscribeFunction(s.prefix + "_HIL", &Relay::on_b_hil, this);
    thread_ = std::thread([this] { run(); });
  }
  ~Relay() { stop(); }
  bool good() { return a_.good() && b_.good(); }
  std::int64_t forwarded() const { return forwarded_; }
  std::int64_t dropped() const { return dropped_; }
  /// The frames whose ADC (adc_t) and DAC (dac_t) messages were dropped, in order; read
  /// after the relay is destroyed or stopped (the relay thread appends to them).
  const std::vector<std::int64_t>& adc_dropped_frames() const { return adc_dropped_; }
  const std::vector<std::int64_t>& dac_dropped_frames() const { return dac_dropped_; }
  void stop() {
    if (!stop_.exchange(true)) thread_.join();
  }

 private:
  struct Due {
    std::int64_t t, order;
    bool to_b;
    std::string channel;
    std::vector<char> data;
    bool operator>(const Due& o) const { return t != o.t ? t > o.t : order > o.order; }
  };
  static std::int64_t now() {
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
  }
  // hil_run_t: 8-byte fingerprint, int64 wall_time_ns, then the string role (int32 length
  // with its NUL, big-endian, then the bytes).
  static std::string role_of(const lcm::ReceiveBuffer* rb) {
    if (rb->data_size < 20) return "";
    const auto* d = static_cast<const unsigned char*>(rb->data);
    const std::uint32_t n = (d[16] << 24) | (d[17] << 16) | (d[18] << 8) | d[19];
    if (n == 0 || 20 + n > rb->data_size) return "";
    return std::string(reinterpret_cast<const char*>(d + 20), n - 1);
  }
  // adc_t and dac_t: 8-byte fingerprint, int64 sequence, then int64 frame (big-endian).
  static std::int64_t frame_of(const lcm::ReceiveBuffer* rb) {
    if (rb->data_size < 24) return -1;
    const auto* d = static_cast<const unsigned char*>(rb->data);
    std::uint64_t f = 0;
    for (int i = 16; i < 24; ++i) f = (f << 8) | d[i];
    return static_cast<std::int64_t>(f);
  }
  void forward(const lcm::ReceiveBuffer* rb, const std::string& ch, bool to_b, bool lossy) {
    if (lossy && std::uniform_real_distribution<double>(0, 1)(rng_) < s_.loss) {
      ++dropped_;
      (to_b ? adc_dropped_ : dac_dropped_).push_back(frame_of(rb));
      return;
    }
    const double d = s_.delay_s + std::uniform_real_distribution<double>(-s_.jitter_s, s_.jitter_s)(rng_);
    const auto* p = static_cast<const char*>(rb->data);
    due_.push({now() + static_cast<std::int64_t>(std::max(0.0, d) * 1e9), order_++, to_b, ch,
               std::vector<char>(p, p + rb->data_size)});
  }
  static void on_a_adc(const lcm::ReceiveBuffer* rb, const std::string& ch, Relay* r) {
    r->forward(rb, ch, true, true);
  }
  static void on_b_dac(const lcm::ReceiveBuffer* rb, const std::string& ch, Relay* r) {
    r->forward(rb, ch, false, true);
  }
  // Each side hears its own HIL messages back (multicast loop): only the other's go on.
  static void on_a_hil(const lcm::ReceiveBuffer* rb, const std::string& ch, Relay* r) {
    if (role_of(rb) == "plant") r->forward(rb, ch, true, false);
  }
  static void on_b_hil(const lcm::ReceiveBuffer* rb, const std::string& ch, Relay* r) {
    if (role_of(rb) == "digital") r->forward(rb, ch, false, false);
  }
  void run() {
    while (!stop_) {
      const std::int64_t t = now();
      while (!due_.empty() && due_.top().t <= t) {
        const Due& d = due_.top();
        (d.to_b ? b_ : a_).publish(d.channel, d.data.data(), static_cast<unsigned>(d.data.size()));
        ++forwarded_;
        due_.pop();
      }
      int timeout_ms = 20;
      if (!due_.empty())
        timeout_ms = static_cast<int>(std::min<std::int64_t>(20, (due_.top().t - t) / 1000000));
      pollfd p[2] = {{a_.getFileno(), POLLIN, 0}, {b_.getFileno(), POLLIN, 0}};
      // Sub-millisecond delays: poll's resolution is 1 ms, so the last stretch is slept.
      if (!due_.empty() && timeout_ms == 0) {
        const timespec ts{0, static_cast<long>(std::max<std::int64_t>(0, due_.top().t - t))};
        if (::poll(p, 2, 0) <= 0) {
          nanosleep(&ts, nullptr);
          continue;
        }
      } else if (::poll(p, 2, timeout_ms) <= 0) {
        continue;
      }
      if (p[0].revents & POLLIN) a_.handle();
      if (p[1].revents & POLLIN) b_.handle();
    }
  }

  Settings s_;
  lcm::LCM a_, b_;
  std::mt19937 rng_;
  std::priority_queue<Due, std::vector<Due>, std::greater<Due>> due_;
  std::int64_t order_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> forwarded_{0}, dropped_{0};
  std::vector<std::int64_t> adc_dropped_, dac_dropped_;
  std::thread thread_;
};

}  // namespace hiltest
