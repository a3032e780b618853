#pragma once
// A Transport that wraps another one, passes everything through unchanged, and hands
// every byte read to a callback before the reader's own handler sees it. Recording
// uses it to store the device's bytes exactly as they arrived while the session parses
// the same bytes; unlike RecordingTransport (a raw-log file) it keeps nothing itself.
//
// The callback runs on the transport's executor, inside the read's completion, with a
// view that is valid only during the call. Writes are not teed: what a host sends is
// not part of a device's log.
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>

#include "stepcal/transport/transport.hpp"

namespace stepcal::transport {

using ReadTee = std::function<void(std::span<const std::uint8_t>)>;

class TeeTransport final : public Transport {
 public:
  // `inner` must not be null.
  TeeTransport(std::unique_ptr<Transport> inner, ReadTee on_read);
  ~TeeTransport() override = default;
  TeeTransport(const TeeTransport&) = delete;
  TeeTransport& operator=(const TeeTransport&) = delete;

  [[nodiscard]] boost::asio::any_io_executor executor() const override { return inner_->executor(); }
  void async_read_some(std::span<std::uint8_t> buffer, ReadHandler handler) override;
  void async_write(std::span<const std::uint8_t> bytes, WriteHandler handler) override {
    inner_->async_write(bytes, std::move(handler));
  }
  void close() noexcept override { inner_->close(); }
  [[nodiscard]] bool is_open() const noexcept override { return inner_->is_open(); }
  std::error_code set_baud(std::uint32_t baud) override { return inner_->set_baud(baud); }
  void discard_input() noexcept override { inner_->discard_input(); }
  [[nodiscard]] std::string name() const override { return inner_->name(); }

 private:
  std::unique_ptr<Transport> inner_;
  // Shared with pending reads, so a read completing after the tee was destroyed
  // (its handler already queued) still finds a valid callback.
  std::shared_ptr<ReadTee> on_read_;
};

}  // namespace stepcal::transport
