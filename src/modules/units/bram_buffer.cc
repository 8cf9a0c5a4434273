#include "modules/units/bram_buffer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>

#include "modules/ceil_div.h"

namespace td3sim::modules {

BramBuffer::BramBuffer(const std::string& name, const BramConfig& config, const UnitContext&)
    : UnitModel(name), config_(config) {
  if (config.capacity_kib < 0 || config.word_bits < 1 || config.ports < 1 || config.latency < 0) {
    throw std::invalid_argument(name +
                                ": capacity_kib >= 0, word_bits and ports >= 1, latency >= 0");
  }
}

void BramBuffer::reserve(const std::string& region, int64_t bytes) {
  if (!sized_to_peak() && reserved_ + bytes > capacity_bytes()) {
    throw std::invalid_argument(
        name() + ": region '" + region + "' of " + std::to_string(bytes) + " bytes does not fit (" +
        std::to_string(capacity_bytes() - reserved_) + " of " + std::to_string(capacity_bytes()) +
        " bytes left); raise capacity_kib");
  }
  reserved_ += bytes;
  peak_ = std::max(peak_, occupancy_bytes());
}

void BramBuffer::fill(int64_t bytes) {
  dynamic_ += bytes;
  peak_ = std::max(peak_, occupancy_bytes());
  if (!warned_ && !sized_to_peak() && occupancy_bytes() > capacity_bytes()) {
    warned_ = true;
    spdlog::warn("{}: holds {} bytes, more than its {}; raise capacity_kib", name(),
                 occupancy_bytes(), capacity_bytes());
  }
}

int64_t BramBuffer::port_words(int64_t bytes) const {
  if (bytes <= 0) return 0;
  if (config_.stored_as == StoredAs::pe_format) {  // packed: whole values to a port word
    const int64_t per_word = std::max(1, config_.word_bits / config_.value_bits);
    const int64_t values = ceil_div(bytes, int64_t{sizeof(float)});  // accesses carry fp32 values
    return ceil_div(values, per_word);
  }
  return ceil_div(bytes * 8, config_.word_bits);
}

uint64_t BramBuffer::cycles(int64_t bytes) const {
  if (bytes <= 0) return 0;
  return static_cast<uint64_t>(config_.latency + ceil_div(port_words(bytes), config_.ports));
}

int64_t BramBuffer::blocks(int width, int64_t block_bits) const {
  const int64_t banks = ceil_div(config_.ports, 2);
  const int64_t depth = ceil_div(ceil_div(capacity_bytes() * 8, config_.word_bits), banks);
  if (config_.stored_as == StoredAs::pe_format) {
    return banks * ceil_div(depth * config_.value_bits, block_bits);
  }
  return banks * ceil_div(config_.word_bits, width) * ceil_div(depth, block_bits / width);
}

int64_t BramBuffer::bram36() const {
  return config_.memory == Memory::bram ? blocks(36, 36 * 1024) : 0;
}

int64_t BramBuffer::uram288() const {
  return config_.memory == Memory::uram ? blocks(72, 72 * 4096) : 0;
}

Resources BramBuffer::resources(const Costing&) const {
  return {0, 0, static_cast<double>(bram36()), 0, static_cast<double>(uram288())};
}

Status BramBuffer::access(const Access& a, uint64_t& cycles) {
  const bool occupancy_only = a.command == Access::Command::none;
  if (occupancy_only && (!a.occupancy.any() || a.bytes != 0)) return Status::command_error;
  cycles = this->cycles(a.bytes);
  // What the ports moved: the access's bytes, or its packed words when stored as pe_format.
  const int64_t moved = config_.stored_as == StoredAs::pe_format
                            ? port_words(a.bytes) * config_.word_bits / 8
                            : a.bytes;
  if (a.command == Access::Command::read) {
    stats_.count(Counter::bytes_read, static_cast<uint64_t>(moved));
  } else if (a.command == Access::Command::write) {
    stats_.count(Counter::bytes_written, static_cast<uint64_t>(moved));
  }
  stats_.busy(cycles);
  if (a.occupancy.drain) drain();
  release(a.occupancy.release);
  fill(a.occupancy.fill);
  return Status::ok;
}

}  // namespace td3sim::modules
