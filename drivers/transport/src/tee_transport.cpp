#include "stepcal/transport/tee_transport.hpp"

#include <utility>

namespace stepcal::transport {

TeeTransport::TeeTransport(std::unique_ptr<Transport> inner, ReadTee on_read)
    : inner_(std::move(inner)), on_read_(std::make_shared<ReadTee>(std::move(on_read))) {}

void TeeTransport::async_read_some(std::span<std::uint8_t> buffer, ReadHandler handler) {
  inner_->async_read_some(buffer, [tee = on_read_, buffer, handler = std::move(handler)](std::error_code ec,
                                                                                          std::size_t n) {
    // Bytes of a read that also reported an error are passed on too: they did arrive.
    if (n > 0 && *tee) (*tee)(std::span<const std::uint8_t>(buffer.data(), n));
    handler(ec, n);
  });
}

}  // namespace stepcal::transport
