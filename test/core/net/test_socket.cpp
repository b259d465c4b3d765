// Endpoint parsing and the loopback behaviour of UdpSocket, TcpStream and TcpListener (127.0.0.1, ephemeral
// ports, short timeouts: every test ends by itself).
#include <gtest/gtest.h>

#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <numeric>
#include <thread>
#include <vector>

#include "ardrone_nav/core/net/endpoint.h"
#include "ardrone_nav/core/net/socket.h"

using namespace ardrone_nav::core;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

double elapsedMs(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

UdpSocket bindLoopbackUdp() {
  auto s = UdpSocket::bind(Endpoint::loopback(0));
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return std::move(s).value();
}

}  // namespace

TEST(Endpoint, ParsesAddressAndPort) {
  auto e = Endpoint::parse("127.0.0.1:5554");
  ASSERT_TRUE(e.ok()) << e.error().message;
  EXPECT_EQ(e.value().address, 0x7f000001u);
  EXPECT_EQ(e.value().port, 5554);
  EXPECT_EQ(e.value().toString(), "127.0.0.1:5554");
  EXPECT_EQ(Endpoint::parse("192.168.1.1:0").value(), Endpoint(0xc0a80101u, 0));
  EXPECT_EQ(Endpoint::parse("255.255.255.255:65535").value().toString(), "255.255.255.255:65535");
}

TEST(Endpoint, DefaultPortAndBareAddress) {
  EXPECT_EQ(Endpoint::parse("192.168.1.1", 5556).value(), Endpoint(0xc0a80101u, 5556));
  EXPECT_EQ(Endpoint::parse("192.168.1.1:7", 5556).value().port, 7);
  EXPECT_EQ(Endpoint::parseAddress("10.0.0.2").value(), 0x0a000002u);
  EXPECT_EQ(ipv4ToString(0x0a000002u), "10.0.0.2");
}

TEST(Endpoint, RejectsMalformedText) {
  for (const char* bad : {"", "127.0.0.1", "127.0.0.1:", "127.0.0.1:65536", "127.0.0.1:-1", "127.0.0.1:5x",
                          "127.0.0:80", "256.0.0.1:80", "localhost:80", ":80", "127.0.0.1:123456",
                          "1.2.3.4.5:6", " 1.2.3.4:5", "0x7f.0.0.1:5"}) {
    auto e = Endpoint::parse(bad);
    EXPECT_FALSE(e.ok()) << bad;
    if (!e.ok()) {
      EXPECT_EQ(e.error().code, NetErrorCode::kInvalidArgument);
      EXPECT_NE(e.error().message.find("bad IPv4 endpoint"), std::string::npos) << e.error().message;
    }
  }
}

TEST(UdpSocket, EphemeralPortRoundTripWithSource) {
  UdpSocket a = bindLoopbackUdp();
  UdpSocket b = bindLoopbackUdp();
  const Endpoint ea = a.localEndpoint().value();
  const Endpoint eb = b.localEndpoint().value();
  EXPECT_NE(ea.port, 0);
  EXPECT_NE(ea.port, eb.port);

  const std::vector<std::uint8_t> trigger = {1, 0, 0, 0};
  auto sent = a.sendTo(eb, trigger);
  ASSERT_TRUE(sent.ok()) << sent.error().message;
  EXPECT_EQ(sent.value(), 4u);

  std::uint8_t buf[64];
  auto got = b.receiveFrom(buf, sizeof buf, 1s);
  ASSERT_TRUE(got.ok()) << got.error().message;
  EXPECT_EQ(got.value().size, 4u);
  EXPECT_FALSE(got.value().truncated());
  EXPECT_EQ(got.value().source, ea);  // the address a drone replies to
  EXPECT_EQ(std::memcmp(buf, trigger.data(), 4), 0);

  // And back to the source it reported.
  ASSERT_TRUE(b.sendTo(got.value().source, buf, 4).ok());
  auto back = a.receiveFrom(buf, sizeof buf, 1s);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back.value().source, eb);
}

TEST(UdpSocket, ReceiveTimesOut) {
  UdpSocket a = bindLoopbackUdp();
  std::uint8_t buf[16];
  const auto t0 = Clock::now();
  auto got = a.receiveFrom(buf, sizeof buf, 30ms);
  ASSERT_FALSE(got.ok());
  EXPECT_EQ(got.error().code, NetErrorCode::kTimeout);
  EXPECT_GE(elapsedMs(t0), 29.0);
  EXPECT_LT(elapsedMs(t0), 1000.0);

  auto now = a.receiveFrom(buf, sizeof buf, kNoWait);
  ASSERT_FALSE(now.ok());
  EXPECT_EQ(now.error().code, NetErrorCode::kTimeout);
  auto ready = a.waitReadable(kNoWait);
  ASSERT_TRUE(ready.ok());
  EXPECT_FALSE(ready.value());
}

TEST(UdpSocket, ReportsTruncation) {
  UdpSocket a = bindLoopbackUdp();
  UdpSocket b = bindLoopbackUdp();
  std::vector<std::uint8_t> big(2120);
  std::iota(big.begin(), big.end(), 0);
  ASSERT_TRUE(a.sendTo(b.localEndpoint().value(), big).ok());
  std::uint8_t small[100];
  auto got = b.receiveFrom(small, sizeof small, 1s);
  ASSERT_TRUE(got.ok()) << got.error().message;
  EXPECT_EQ(got.value().size, 100u);
  EXPECT_EQ(got.value().original_size, 2120u);
  EXPECT_TRUE(got.value().truncated());
  EXPECT_EQ(small[99], 99);
}

TEST(UdpSocket, WaitReadableOnSeveralSockets) {
  UdpSocket a = bindLoopbackUdp();
  UdpSocket b = bindLoopbackUdp();
  UdpSocket c = bindLoopbackUdp();
  auto none = waitReadable({a.fd(), b.fd()}, 10ms);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none.value(), (std::vector<bool>{false, false}));
  ASSERT_TRUE(c.sendTo(b.localEndpoint().value(), "x", 1).ok());
  auto one = waitReadable({a.fd(), b.fd()}, 1s);
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(one.value(), (std::vector<bool>{false, true}));
}

TEST(UdpSocket, BindConflictAndClosedSocketAreErrors) {
  UdpSocket a = bindLoopbackUdp();
  auto again = UdpSocket::bind(a.localEndpoint().value());
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.error().code, NetErrorCode::kSystem);
  EXPECT_EQ(again.error().errno_value, EADDRINUSE);
  EXPECT_NE(again.error().message.find(a.localEndpoint().value().toString()), std::string::npos)
      << again.error().message;

  UdpSocket closed;
  auto r = closed.sendTo(Endpoint::loopback(9), "x", 1);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, NetErrorCode::kInvalidArgument);
}

TEST(UdpSocket, MovedSocketKeepsWorking) {
  UdpSocket a = bindLoopbackUdp();
  const Endpoint ea = a.localEndpoint().value();
  UdpSocket moved = std::move(a);
  EXPECT_FALSE(a.valid());  // NOLINT(bugprone-use-after-move): the moved-from state is specified
  UdpSocket sender = bindLoopbackUdp();
  ASSERT_TRUE(sender.sendTo(ea, "ok", 2).ok());
  char buf[4];
  EXPECT_TRUE(moved.receiveFrom(buf, sizeof buf, 1s).ok());
}

namespace {
void onUsr1(int) {}
}  // namespace

// A signal that interrupts the wait must neither fail the call nor shorten or lose its deadline.
TEST(UdpSocket, SignalDuringWaitDoesNotBreakTimeout) {
  struct sigaction sa {};
  struct sigaction old {};
  sa.sa_handler = onUsr1;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: ppoll really returns EINTR
  ASSERT_EQ(sigaction(SIGUSR1, &sa, &old), 0);

  UdpSocket a = bindLoopbackUdp();
  std::atomic<bool> done{false};
  const pthread_t self = pthread_self();
  std::thread poker([&] {
    for (int i = 0; i < 5 && !done; ++i) {
      std::this_thread::sleep_for(20ms);
      pthread_kill(self, SIGUSR1);
    }
  });
  std::uint8_t buf[8];
  const auto t0 = Clock::now();
  auto got = a.receiveFrom(buf, sizeof buf, 200ms);
  const double ms = elapsedMs(t0);
  done = true;
  poker.join();
  sigaction(SIGUSR1, &old, nullptr);
  ASSERT_FALSE(got.ok());
  EXPECT_EQ(got.error().code, NetErrorCode::kTimeout) << got.error().message;
  EXPECT_GE(ms, 199.0);
  EXPECT_LT(ms, 2000.0);
}

TEST(Tcp, ConnectAcceptReadWriteClose) {
  auto listener = TcpListener::listen(Endpoint::loopback(0));
  ASSERT_TRUE(listener.ok()) << listener.error().message;
  const Endpoint server = listener.value().localEndpoint().value();
  EXPECT_NE(server.port, 0);

  auto client = TcpStream::connect(server, 1s);
  ASSERT_TRUE(client.ok()) << client.error().message;
  auto accepted = listener.value().accept(1s);
  ASSERT_TRUE(accepted.ok()) << accepted.error().message;
  TcpStream& s = accepted.value();
  TcpStream& c = client.value();
  EXPECT_EQ(s.remoteEndpoint().value(), c.localEndpoint().value());
  EXPECT_EQ(c.remoteEndpoint().value(), server);
  EXPECT_TRUE(s.setNoDelay(true).ok());

  // Nothing yet: a short read times out.
  std::uint8_t buf[4096];
  auto early = c.read(buf, sizeof buf, 20ms);
  ASSERT_FALSE(early.ok());
  EXPECT_EQ(early.error().code, NetErrorCode::kTimeout);

  // A large write completes through partial sends while the other side reads.
  std::vector<std::uint8_t> data(3u << 20);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>(i * 7 + (i >> 11));
  std::vector<std::uint8_t> received;
  std::thread reader([&] {
    for (;;) {
      auto r = c.read(buf, sizeof buf, 2s);
      if (!r.ok()) {
        EXPECT_EQ(r.error().code, NetErrorCode::kClosed) << r.error().message;
        return;
      }
      received.insert(received.end(), buf, buf + r.value());
    }
  });
  auto w = s.writeAll(data.data(), data.size(), 5s);
  EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message);
  EXPECT_TRUE(s.shutdownWrite().ok());
  reader.join();
  EXPECT_EQ(received, data);
}

TEST(Tcp, AcceptTimesOutAndRefusedConnectIsAnError) {
  auto listener = TcpListener::listen(Endpoint::loopback(0));
  ASSERT_TRUE(listener.ok());
  const Endpoint server = listener.value().localEndpoint().value();
  auto none = listener.value().accept(20ms);
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().code, NetErrorCode::kTimeout);

  listener.value().close();
  auto refused = TcpStream::connect(server, 1s);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, NetErrorCode::kSystem);
  EXPECT_EQ(refused.error().errno_value, ECONNREFUSED);
  EXPECT_NE(refused.error().message.find(server.toString()), std::string::npos) << refused.error().message;
}

TEST(Tcp, WriteToClosedPeerIsAnErrorNotASignal) {
  auto listener = TcpListener::listen(Endpoint::loopback(0));
  ASSERT_TRUE(listener.ok());
  auto client = TcpStream::connect(listener.value().localEndpoint().value(), 1s);
  ASSERT_TRUE(client.ok());
  auto accepted = listener.value().accept(1s);
  ASSERT_TRUE(accepted.ok());
  accepted.value().close();
  std::vector<std::uint8_t> chunk(64 * 1024, 0x55);
  NetStatus last = netOk();
  // The first writes may still be buffered; the peer's RST turns a later one into EPIPE/ECONNRESET.
  for (int i = 0; i < 200 && last.ok(); ++i) {
    last = client.value().writeAll(chunk.data(), chunk.size(), 200ms);
    if (last.ok()) std::this_thread::sleep_for(1ms);
  }
  ASSERT_FALSE(last.ok());
  EXPECT_TRUE(last.error().errno_value == EPIPE || last.error().errno_value == ECONNRESET) << last.error().message;
}

TEST(UdpSocket, HugeTimeoutMeansNoLimitAndDoesNotOverflow) {
  UdpSocket a = bindLoopbackUdp();
  UdpSocket b = bindLoopbackUdp();
  ASSERT_TRUE(a.sendTo(b.localEndpoint().value(), "x", 1).ok());
  std::uint8_t buf[4];
  auto got = b.receiveFrom(buf, sizeof buf, Timeout::max());
  ASSERT_TRUE(got.ok()) << got.error().message;
  EXPECT_EQ(got.value().size, 1u);
}
