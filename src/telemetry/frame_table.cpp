#include "hybridsim/telemetry/frame_table.hpp"

#include <stdexcept>

namespace hybridsim {

namespace {

// The packed-row index of each CSV value column, in csv_field's order (the one definition).
std::vector<std::size_t> csv_order(const FrameLayout& L) {
  std::vector<std::size_t> order(L.width());
  for (std::size_t f = 0; f < order.size(); ++f) order[f] = L.index(L.csv_field(f));
  return order;
}

}  // namespace

FrameTable::FrameTable(const Emulator& emulator, std::int64_t capacity)
    : layout_(FrameLayout::of(emulator)),
      columns_(csv_columns(layout_, frame_names(emulator))),
      order_(csv_order(layout_)),
      capacity_(capacity < 0 ? 0 : capacity) {
  const auto n = static_cast<std::size_t>(capacity_);
  frame_.reserve(n);
  t_.reserve(n);
  values_.reserve(n * layout_.width());
}

void FrameTable::on_frame(const FrameRecord& r) {
  if (static_cast<std::int64_t>(frame_.size()) >= capacity_) {
    ++dropped_;
    return;
  }
  frame_.push_back(r.frame);
  t_.push_back(r.t);
  const std::size_t at = values_.size();
  values_.resize(at + layout_.width());  // within the reserved room: no allocation
  layout_.pack(r, values_.data() + at);
}

void FrameTable::copy_column(std::size_t c, double* out) const {
  if (c < 2 || c >= columns_.size())
    throw std::out_of_range("FrameTable: no value column " + std::to_string(c));
  const std::size_t w = layout_.width(), k = order_[c - 2];
  const double* v = values_.data() + k;
  for (std::size_t i = 0, n = rows(); i < n; ++i) out[i] = v[i * w];
}

double FrameTable::bytes_for(const Emulator& emulator, std::int64_t frames) {
  return static_cast<double>(frames) * static_cast<double>(FrameLayout::of(emulator).width() + 2) * 8.0;
}

}  // namespace hybridsim
