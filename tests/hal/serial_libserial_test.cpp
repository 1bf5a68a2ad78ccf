// The libserial backend on a pseudo-terminal: the test holds the master end, the port under test
// opens the slave through libserial, as it would open /dev/ttyUSB0.
#include "hal/serial/libserial_port.h"

#include <fcntl.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace er::hal {
namespace {

struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) return;
    char name[128];
    if (ptsname_r(master, name, sizeof name) == 0) slave = name;
    termios t{};
    tcgetattr(master, &t);
    cfmakeraw(&t);
    tcsetattr(master, TCSANOW, &t);
  }
  ~Pty() {
    if (master >= 0) close(master);
  }
  void Send(const std::string& s) const { ASSERT_EQ(write(master, s.data(), s.size()), (ssize_t)s.size()); }
  std::string Receive(std::size_t n) const {
    std::string out;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    char buf[64];
    fcntl(master, F_SETFL, O_NONBLOCK);
    while (out.size() < n && std::chrono::steady_clock::now() < deadline) {
      const ssize_t r = read(master, buf, sizeof buf);
      if (r > 0) out.append(buf, static_cast<std::size_t>(r));
      else std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return out;
  }
};

TEST(LibSerialPort, ReadsLinesWritesBytesAndTimesOut) {
  Pty pty;
  ASSERT_FALSE(pty.slave.empty());
  std::unique_ptr<LibSerialPort> port;
  Status s = LibSerialPort::Open(pty.slave, SerialPortOptions{}, port);
  ASSERT_TRUE(s.ok()) << s.ToString();
  EXPECT_EQ(port->Name(), pty.slave);

  pty.Send("ok\r\n<Idle|MPos:0.000,0.000,0.000>\r\n");
  std::string line;
  ASSERT_TRUE(port->ReadLine(line, Ms(200)).ok());
  EXPECT_EQ(line, "ok");
  ASSERT_TRUE(port->ReadLine(line, Ms(200)).ok());
  EXPECT_EQ(line, "<Idle|MPos:0.000,0.000,0.000>");

  // A line cut by a timeout is completed by the next read, not lost.
  pty.Send("Grbl 1.1h");
  const auto t0 = std::chrono::steady_clock::now();
  s = port->ReadLine(line, Ms(50));
  const double waited =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(s.code(), Code::kTimeout) << s.ToString();
  EXPECT_GE(waited, 45.0);
  EXPECT_LT(waited, 150.0);
  pty.Send(" ['$' for help]\r\n");
  ASSERT_TRUE(port->ReadLine(line, Ms(200)).ok());
  EXPECT_EQ(line, "Grbl 1.1h ['$' for help]");

  ASSERT_TRUE(port->Write("$$\n?").ok());
  EXPECT_EQ(pty.Receive(4), "$$\n?");

  // Flush drops what is buffered, including a partial line.
  pty.Send("stale\r\npart");
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(port->Flush().ok());
  pty.Send("fresh\n");
  ASSERT_TRUE(port->ReadLine(line, Ms(200)).ok());
  EXPECT_EQ(line, "fresh");
}

TEST(LibSerialPort, DtrResetIsUnsupportedOnAPty) {
  Pty pty;
  std::unique_ptr<LibSerialPort> port;
  ASSERT_TRUE(LibSerialPort::Open(pty.slave, SerialPortOptions{}, port).ok());
  EXPECT_EQ(port->Reset().code(), Code::kUnsupported);
}

TEST(LibSerialPort, OpenFailuresNameThePort) {
  std::unique_ptr<LibSerialPort> port;
  Status s = LibSerialPort::Open("/dev/eigenrig-no-such-tty", SerialPortOptions{}, port);
  EXPECT_EQ(s.code(), Code::kNotFound) << s.ToString();
  EXPECT_NE(s.message().find("/dev/eigenrig-no-such-tty"), std::string::npos);
  EXPECT_EQ(port, nullptr);
  SerialPortOptions bad;
  bad.baud = 12345;
  s = LibSerialPort::Open("/dev/null", bad, port);
  EXPECT_EQ(s.code(), Code::kInvalidArgument);
  EXPECT_NE(s.message().find("12345"), std::string::npos);
}

TEST(LibSerialPort, OptionsCheck) {
  EXPECT_TRUE(SerialPortOptions{}.Check().ok());
  EXPECT_TRUE(SupportedBaud(115200));
  EXPECT_TRUE(SupportedBaud(9600));
  EXPECT_FALSE(SupportedBaud(115201));
  SerialPortOptions o;
  o.parity = "mark";
  EXPECT_FALSE(o.Check().ok());
  o = {};
  o.stop_bits = 3;
  EXPECT_FALSE(o.Check().ok());
  o = {};
  o.character_size = 9;
  EXPECT_FALSE(o.Check().ok());
  o = {};
  o.flow_control = "hardware";
  EXPECT_TRUE(o.Check().ok());
}

}  // namespace
}  // namespace er::hal
