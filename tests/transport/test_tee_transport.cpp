// TeeTransport: read bytes reach the callback exactly once, in order, before the reader's
// handler; writes pass through untouched and are not teed; errors pass through.
#include <doctest/doctest.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <vector>

#include <boost/asio/io_context.hpp>

#include "asio_wait.hpp"
#include "stepcal/transport/byte_pipe.hpp"
#include "stepcal/transport/fd_transport.hpp"
#include "stepcal/transport/tee_transport.hpp"

using namespace stepcal;
using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;

TEST_CASE("tee transport: every byte read goes to the callback first, writes are passed on only") {
  boost::asio::io_context io;
  auto pipe = transport::make_byte_pipe();
  REQUIRE(pipe);
  auto& [host_end, device_end] = *pipe;
  auto fd = transport::FdTransport::dup_of(io.get_executor(), host_end.native_handle(), "pipe");
  REQUIRE(fd);
  Bytes teed;
  Bytes read_back;
  bool tee_saw_before_handler = true;
  transport::TeeTransport tee(std::move(*fd), [&](std::span<const std::uint8_t> b) { teed.insert(teed.end(), b.begin(), b.end()); });
  CHECK(tee.name() == "pipe");
  CHECK(tee.is_open());

  Bytes sent(3000);
  for (std::size_t i = 0; i < sent.size(); ++i) sent[i] = static_cast<std::uint8_t>(i * 7);
  REQUIRE(device_end.write(sent));

  std::vector<std::uint8_t> buf(512);
  bool failed = false;
  std::function<void()> read_more = [&] {
    tee.async_read_some(buf, [&](std::error_code ec, std::size_t n) {
      if (ec) {
        failed = true;
        return;
      }
      read_back.insert(read_back.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
      tee_saw_before_handler = tee_saw_before_handler && teed.size() == read_back.size();
      if (read_back.size() < sent.size()) read_more();
    });
  };
  read_more();
  REQUIRE(test::run_until(io, [&] { return read_back.size() >= sent.size() || failed; }, 5000ms));
  CHECK(read_back == sent);
  CHECK(teed == sent);
  CHECK(tee_saw_before_handler);

  // A write reaches the device and is not teed.
  const Bytes cmd{0xFA, 0xFF, 0x30, 0x00, 0xD1};
  bool written = false;
  tee.async_write(cmd, [&](std::error_code ec, std::size_t n) { written = !ec && n == cmd.size(); });
  REQUIRE(test::run_until(io, [&] { return written; }, 5000ms));
  Bytes got(cmd.size());
  auto n = device_end.read(got, 2000ms);
  REQUIRE(n);
  CHECK(*n == cmd.size());
  CHECK(got == cmd);
  CHECK(teed.size() == sent.size());

  // The device goes away: the reader sees the error, the callback nothing more.
  device_end.close();
  bool got_error = false;
  tee.async_read_some(buf, [&](std::error_code ec, std::size_t) { got_error = static_cast<bool>(ec); });
  REQUIRE(test::run_until(io, [&] { return got_error; }, 5000ms));
  CHECK(teed.size() == sent.size());
  tee.close();
  CHECK_FALSE(tee.is_open());
}
