// A serial port in raw mode (POSIX termios): a USB serial adapter (U2D2, USB2Dynamixel, FTDI)
// or a pseudo-terminal. Opened exclusively (TIOCEXCL), so a second program cannot talk on the
// same bus at the same time. Errors name the port.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace ijpf::dynamixel {

class SerialError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The rates termios has a constant for, 9600 to 4 Mbps (the Dynamixel rates among them).
const std::vector<int>& supported_bauds();
// "57600, 115200, ..." for error messages.
std::string supported_bauds_text();
// termios's speed_t constant for a baud (B57600, ...); 0 if it has none.
unsigned int termios_speed(int baud);

class SerialPort {
 public:
  // Throws SerialError naming the port: no such device, busy, not a tty, or an unsupported baud.
  SerialPort(std::string path, int baud);
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  const std::string& path() const { return path_; }
  int baud() const { return baud_; }
  int native_handle() const { return fd_; }  // for hal::arm_emergency_write

  // Writes everything (waits until the adapter has taken it). Throws SerialError.
  void write(const std::uint8_t* data, std::size_t size);
  // Reads what is there, waiting at most timeout_s for the first byte; returns the count (0 on
  // timeout). Throws SerialError if the device went away.
  std::size_t read(std::uint8_t* data, std::size_t capacity, double timeout_s);
  // Drops unread input (stale replies) and unsent output.
  void flush();

 private:
  std::string path_;
  int baud_;
  int fd_ = -1;
};

}  // namespace ijpf::dynamixel
