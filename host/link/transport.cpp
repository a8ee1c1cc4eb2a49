#include "host/link/transport.hpp"

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/serial_port.hpp>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "common/posix/serial_tty.hpp"
#include "host/link/fd_io.hpp"

namespace gaitlab::host {
namespace {

namespace asio = boost::asio;

std::string open_error_text(int err) {
  switch (err) {
    case ENOENT:
      return "no such port";
    case EACCES:
      return "permission denied - add yourself to the dialout group";
    case EBUSY:
      return "port busy - another program has it open";
    default:
      return std::strerror(err);
  }
}

// Asio owns the descriptor (open, close); reads and writes go to the descriptor directly so the
// session's reader thread and its writers never share Asio's per-object state.
class SerialTransport final : public Transport {
 public:
  SerialTransport(const std::string& path, uint32_t baud)
      : path_(path), baud_(baud), port_(io_), what_("serial " + path) {
    boost::system::error_code ec;
    port_.open(path, ec);
    if (ec) {
      const int err = ec.category() == boost::system::system_category() ? ec.value() : 0;
      throw LinkError("cannot open serial port " + path + ": " +
                      (err != 0 ? open_error_text(err) : ec.message()));
    }
    const int err = posix::set_raw_8n1(port_.native_handle(), baud);
    if (err != 0)
      throw LinkError("cannot set " + std::to_string(baud) + " baud on " + path + ": " +
                      std::strerror(err));
    const uint32_t actual = posix::read_baud(port_.native_handle());
    // Drivers round to what their divisor can do; more than 2 % off and the board cannot read us.
    if (actual == 0 || std::fabs(static_cast<double>(actual) - baud) > 0.02 * baud)
      throw LinkError("serial port " + path + " does not support " + std::to_string(baud) +
                      " baud (driver set " + std::to_string(actual) + ")");
  }

  void write(const uint8_t* data, size_t len) override {
    detail::fd_write_all(port_.native_handle(), detail::FdKind::Tty, data, len, what_);
  }
  size_t read_some(uint8_t* buf, size_t cap, std::chrono::milliseconds timeout) override {
    return detail::fd_read_some(port_.native_handle(), buf, cap, timeout, what_);
  }
  std::string describe() const override {
    return "serial " + path_ + " @ " + std::to_string(baud_);
  }

 private:
  std::string path_;
  uint32_t baud_;
  asio::io_context io_;
  asio::serial_port port_;
  std::string what_;
};

class TcpTransport final : public Transport {
 public:
  TcpTransport(const std::string& host, uint16_t port)
      : name_(host + ":" + std::to_string(port)), socket_(io_), what_("tcp " + name_) {
    boost::system::error_code ec;
    asio::ip::tcp::resolver resolver(io_);
    const auto endpoints = resolver.resolve(host, std::to_string(port), ec);
    if (ec) throw LinkError("cannot resolve tcp://" + name_ + ": " + ec.message());
    asio::connect(socket_, endpoints, ec);
    if (ec) throw LinkError("cannot connect to tcp://" + name_ + ": " + ec.message());
    // One small frame per command: Nagle would add up to 40 ms to every round trip.
    socket_.set_option(asio::ip::tcp::no_delay(true), ec);
  }

  void write(const uint8_t* data, size_t len) override {
    detail::fd_write_all(socket_.native_handle(), detail::FdKind::Socket, data, len, what_);
  }
  size_t read_some(uint8_t* buf, size_t cap, std::chrono::milliseconds timeout) override {
    return detail::fd_read_some(socket_.native_handle(), buf, cap, timeout, what_);
  }
  std::string describe() const override { return "tcp " + name_; }

 private:
  std::string name_;
  asio::io_context io_;
  asio::ip::tcp::socket socket_;
  std::string what_;
};

}  // namespace

std::unique_ptr<Transport> open_serial(const std::string& path, uint32_t baud) {
  return std::make_unique<SerialTransport>(path, baud);
}

std::unique_ptr<Transport> open_tcp(const std::string& host, uint16_t port) {
  return std::make_unique<TcpTransport>(host, port);
}

std::unique_ptr<Transport> open_transport(const std::string& port, uint32_t baud) {
  const std::string kTcp = "tcp://";
  if (port.rfind(kTcp, 0) != 0) return open_serial(port, baud);
  const std::string rest = port.substr(kTcp.size());
  const size_t colon = rest.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == rest.size())
    throw LinkError("bad port '" + port + "': expected tcp://host:port");
  std::string host = rest.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  const std::string port_text = rest.substr(colon + 1);
  char* end = nullptr;
  const unsigned long number = std::strtoul(port_text.c_str(), &end, 10);
  if (*end != '\0' || number == 0 || number > 65535)
    throw LinkError("bad port '" + port + "': '" + port_text + "' is not a TCP port number");
  return open_tcp(host, static_cast<uint16_t>(number));
}

}  // namespace gaitlab::host
