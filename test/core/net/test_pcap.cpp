// Capture files end to end: pcap written by hand and by PcapWriter, read through libpcap, every supported link
// type, IPv4 fragments of a 2120-byte full-mode navdata datagram in every order, duplicates and conflicts, damaged
// records and files, and a TCP video stream through the TCP reassembler.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "ardrone_nav/core/net/packet.h"
#include "ardrone_nav/core/net/pcap_reader.h"
#include "ardrone_nav/core/net/pcap_writer.h"
#include "ardrone_nav/core/net/tcp_reassembler.h"
#include "capture_fixtures.h"

using namespace ardrone_nav::core;
using namespace ardrone_nav::core::test;

namespace {

void le16(std::vector<std::uint8_t>& v, std::uint16_t x) {
  v.push_back(static_cast<std::uint8_t>(x));
  v.push_back(static_cast<std::uint8_t>(x >> 8));
}
void le32(std::vector<std::uint8_t>& v, std::uint32_t x) {
  le16(v, static_cast<std::uint16_t>(x));
  le16(v, static_cast<std::uint16_t>(x >> 16));
}
void be16(std::vector<std::uint8_t>& v, std::uint16_t x) {
  v.push_back(static_cast<std::uint8_t>(x >> 8));
  v.push_back(static_cast<std::uint8_t>(x));
}
void be32(std::vector<std::uint8_t>& v, std::uint32_t x) {
  be16(v, static_cast<std::uint16_t>(x >> 16));
  be16(v, static_cast<std::uint16_t>(x));
}

std::string tempPath(const std::string& name) { return ::testing::TempDir() + "ardrone_nav_test_pcap_" + name; }

void writeFile(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// The 24-byte bootstrap packet of the protocol doc.
const std::vector<std::uint8_t> kBootstrap = {0x88, 0x77, 0x66, 0x55, 0x10, 0x0c, 0x80, 0x4f, 0x01, 0x00, 0x00, 0x00,
                                              0x00, 0x00, 0x00, 0x00, 0xff, 0xff, 0x08, 0x00, 0xa6, 0x02, 0x00, 0x00};

// One record of Ethernet + IPv4 + UDP written field by field, independently of the core's builder and writer.
std::vector<std::uint8_t> handWrittenCapture(std::uint32_t linktype, bool with_ethernet) {
  std::vector<std::uint8_t> frame;
  if (with_ethernet) {
    for (int i = 0; i < 12; ++i) frame.push_back(static_cast<std::uint8_t>(0x10 + i));  // dst, src MAC
    be16(frame, 0x0800);
  }
  const std::uint16_t ip_total = static_cast<std::uint16_t>(20 + 8 + kBootstrap.size());
  frame.push_back(0x45);
  frame.push_back(0);
  be16(frame, ip_total);
  be16(frame, 0x1234);  // id
  be16(frame, 0);       // flags, offset
  frame.push_back(64);
  frame.push_back(17);
  be16(frame, 0);  // checksum left zero: the reader must not care
  be32(frame, 0xc0a80101u);
  be32(frame, 0xc0a80102u);
  be16(frame, 5554);
  be16(frame, 40001);
  be16(frame, static_cast<std::uint16_t>(8 + kBootstrap.size()));
  be16(frame, 0);
  frame.insert(frame.end(), kBootstrap.begin(), kBootstrap.end());

  std::vector<std::uint8_t> file;
  le32(file, 0xa1b2c3d4u);
  le16(file, 2);
  le16(file, 4);
  le32(file, 0);
  le32(file, 0);
  le32(file, 65535);
  le32(file, linktype);
  le32(file, 1700000000u);  // ts_sec
  le32(file, 250000u);      // ts_usec
  le32(file, static_cast<std::uint32_t>(frame.size()));
  le32(file, static_cast<std::uint32_t>(frame.size()));
  file.insert(file.end(), frame.begin(), frame.end());
  return file;
}

void expectOneUdpDatagram(const CaptureContents& c, const std::vector<std::uint8_t>& payload) {
  ASSERT_TRUE(c.errors.empty()) << c.errors.front().message;
  ASSERT_EQ(c.datagrams.size(), 1u);
  EXPECT_EQ(udpPayload(c.datagrams[0]), payload);
}

}  // namespace

TEST(Pcap, ReadsAHandWrittenEthernetFile) {
  const std::string path = tempPath("hand.pcap");
  writeFile(path, handWrittenCapture(1, true));
  auto reader = CaptureReader::open(path);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_EQ(reader.value().linkType(), LinkType::kEthernet);
  auto c = readAll(reader.value());
  ASSERT_TRUE(c.errors.empty());
  ASSERT_EQ(c.datagrams.size(), 1u);
  const Ipv4Datagram& d = c.datagrams[0];
  EXPECT_EQ(d.identification, 0x1234);
  EXPECT_EQ(d.record, 1u);
  EXPECT_NEAR(d.timestamp, 1700000000.25, 1e-6);
  auto u = parseUdp(d.source, d.destination, d.payload.data(), d.payload.size());
  ASSERT_TRUE(u.ok()) << u.error().message;
  EXPECT_EQ(u.value().source.toString(), "192.168.1.1:5554");
  EXPECT_EQ(u.value().destination.toString(), "192.168.1.2:40001");
  EXPECT_EQ(std::vector<std::uint8_t>(u.value().payload, u.value().payload + u.value().payload_size), kBootstrap);
  std::remove(path.c_str());
}

TEST(Pcap, ReadsAHandWrittenRawFile) {
  auto c = readAll(handWrittenCapture(101, false));  // LINKTYPE_RAW
  ASSERT_EQ(c.datagrams.size(), 1u);
  EXPECT_EQ(udpPayload(c.datagrams[0]), kBootstrap);
}

TEST(Pcap, BuilderMatchesHandWrittenHeaders) {
  // The builder computes checksums where the hand-written frame has zeros; everything else must agree.
  const auto hand = handWrittenCapture(101, false);
  std::vector<std::uint8_t> hand_ip(hand.begin() + 24 + 16, hand.end());
  Ipv4HeaderFields h = udpHeader(kDroneNavdata, kClient, 0x1234);
  auto built = buildIpv4(h, buildUdp(kDroneNavdata, kClient, kBootstrap.data(), kBootstrap.size()));
  ASSERT_EQ(built.size(), hand_ip.size());
  for (std::size_t i = 0; i < built.size(); ++i) {
    if (i == 10 || i == 11 || i == 26 || i == 27) continue;  // IP and UDP checksums
    EXPECT_EQ(built[i], hand_ip[i]) << "byte " << i;
  }
  EXPECT_EQ(internetChecksum(built.data(), 20), 0);  // a correct header checksum sums to zero
}

TEST(Pcap, WriterFileRoundTripWithNanosecondTimestamps) {
  const std::string path = tempPath("ns.pcap");
  {
    auto w = PcapWriter::open(path, LinkType::kEthernet, true);
    ASSERT_TRUE(w.ok()) << w.error().message;
    for (const auto& p : udpPackets(kDroneNavdata, kClient, kBootstrap, 7)) {
      ASSERT_TRUE(w.value().writeIpv4(1700000000.123456789, p).ok());
    }
    ASSERT_TRUE(w.value().close().ok());
  }
  auto reader = PcapReader::open(path);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  auto rec = reader.value().next();
  ASSERT_TRUE(rec.ok());
  ASSERT_TRUE(rec.value().has_value());
  EXPECT_EQ(rec.value()->index, 1u);
  EXPECT_EQ(rec.value()->file_offset, 24u);
  EXPECT_NEAR(rec.value()->timestamp, 1700000000.123456789, 1e-6);
  EXPECT_EQ(rec.value()->captured_length, 14u + 20 + 8 + 24);
  auto end = reader.value().next();
  ASSERT_TRUE(end.ok());
  EXPECT_FALSE(end.value().has_value());
  std::remove(path.c_str());
}

TEST(Pcap, OpenErrorsNameTheFile) {
  auto missing = CaptureReader::open(tempPath("does_not_exist.pcap"));
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, NetErrorCode::kCapture);
  EXPECT_NE(missing.error().message.find("does_not_exist.pcap"), std::string::npos) << missing.error().message;

  auto garbage = CaptureReader::openMemory({'n', 'o', 't', ' ', 'a', ' ', 'p', 'c', 'a', 'p', 0, 0, 0, 0, 0, 0, 0,
                                            0, 0, 0, 0, 0, 0, 0, 0});
  ASSERT_FALSE(garbage.ok());
  EXPECT_EQ(garbage.error().code, NetErrorCode::kCapture);

  auto empty = CaptureReader::openMemory({});
  EXPECT_FALSE(empty.ok());
}

TEST(Pcap, UnsupportedLinkTypeIsAnOpenError) {
  auto bytes = handWrittenCapture(105, false);  // LINKTYPE_IEEE802_11
  auto reader = CaptureReader::openMemory(bytes);
  ASSERT_FALSE(reader.ok());
  EXPECT_NE(reader.error().message.find("not supported"), std::string::npos) << reader.error().message;
}

// ----- IPv4 fragments of a full-mode navdata datagram -------------------------------------------------------

class FragmentOrder : public ::testing::TestWithParam<std::vector<int>> {};

TEST_P(FragmentOrder, ReassemblesTheFullModeDatagram) {
  const auto navdata = patternBytes(2120, 1);
  const std::size_t mtu = GetParam().size() == 2 ? 1500 : 1000;
  const auto frags = udpPackets(kDroneNavdata, kClient, navdata, 0x4242, mtu);
  ASSERT_EQ(frags.size(), GetParam().size());
  std::vector<std::vector<std::uint8_t>> ordered;
  for (int i : GetParam()) ordered.push_back(frags[static_cast<std::size_t>(i)]);
  auto c = readAll(captureOf(ordered));
  expectOneUdpDatagram(c, navdata);
  EXPECT_EQ(c.datagrams[0].fragments, frags.size());
  EXPECT_EQ(c.datagrams[0].record, frags.size());  // completed by the last record
}

INSTANTIATE_TEST_SUITE_P(Pcap, FragmentOrder,
                         ::testing::Values(std::vector<int>{0, 1}, std::vector<int>{1, 0}, std::vector<int>{0, 1, 2},
                                           std::vector<int>{2, 1, 0}, std::vector<int>{1, 2, 0},
                                           std::vector<int>{2, 0, 1}));

TEST(Pcap, FragmentSizesAreThoseOfA1500ByteMtu) {
  const auto frags = udpPackets(kDroneNavdata, kClient, patternBytes(2120, 2), 1);
  ASSERT_EQ(frags.size(), 2u);
  EXPECT_EQ(frags[0].size(), 1500u);              // 20 + 1480
  EXPECT_EQ(frags[1].size(), 20u + 2128 - 1480);  // the rest of UDP header + 2120
}

TEST(Pcap, DuplicatedFragmentsGiveOneDatagram) {
  const auto navdata = patternBytes(2120, 3);
  const auto f = udpPackets(kDroneNavdata, kClient, navdata, 9, 1000);
  auto reader = CaptureReader::openMemory(captureOf({f[0], f[0], f[2], f[1], f[2]}));
  ASSERT_TRUE(reader.ok());
  auto c = readAll(reader.value());
  expectOneUdpDatagram(c, navdata);
  EXPECT_EQ(c.datagrams[0].record, 4u);
  EXPECT_EQ(reader.value().reassemblyStats().duplicates, 1u);
  // The duplicate after completion opens a new, never-completed datagram: it stays pending.
  EXPECT_EQ(reader.value().pendingDatagrams(), 1u);
}

TEST(Pcap, OverlappingFragmentsWithEqualBytesAreAccepted) {
  const auto navdata = patternBytes(2120, 4);
  const auto udp = buildUdp(kDroneNavdata, kClient, navdata.data(), navdata.size());
  const auto h = udpHeader(kDroneNavdata, kClient, 77);
  // [0, 1480) [1000, 2128): the bytes 1000..1480 arrive twice, identical.
  auto a = buildIpv4Fragment(h, udp.data(), 1480, 0, true);
  auto b = buildIpv4Fragment(h, udp.data() + 1000, udp.size() - 1000, 1000, false);
  expectOneUdpDatagram(readAll(captureOf({b, a})), navdata);
}

TEST(Pcap, ConflictingOverlapIsAnErrorAndTheCaptureGoesOn) {
  const auto navdata = patternBytes(2120, 5);
  auto udp = buildUdp(kDroneNavdata, kClient, navdata.data(), navdata.size());
  const auto h = udpHeader(kDroneNavdata, kClient, 78);
  auto a = buildIpv4Fragment(h, udp.data(), 1480, 0, true);
  auto tampered = udp;
  tampered[1200] ^= 0xff;
  auto b = buildIpv4Fragment(h, tampered.data() + 1000, udp.size() - 1000, 1000, false);
  const auto good = udpPackets(kDroneNavdata, kClient, kBootstrap, 79);
  auto c = readAll(captureOf({a, b, good[0]}));
  ASSERT_EQ(c.errors.size(), 1u);
  const CaptureError& e = c.errors[0];
  EXPECT_EQ(e.code, PacketErrorCode::kFragmentConflict);
  EXPECT_FALSE(e.fatal);
  EXPECT_EQ(e.record, 2u);
  EXPECT_EQ(e.offset, 14u + 20 + 200);  // Ethernet + IP header + (1200 - 1000)
  EXPECT_NE(e.message.find("pcap record 2"), std::string::npos) << e.message;
  EXPECT_NE(e.message.find("differ at datagram byte 1200"), std::string::npos) << e.message;
  ASSERT_EQ(c.datagrams.size(), 1u);
  EXPECT_EQ(udpPayload(c.datagrams[0]), kBootstrap);
}

TEST(Pcap, InterleavedDatagramsAreKeptApart) {
  const auto n1 = patternBytes(2120, 6);
  const auto n2 = patternBytes(2120, 7);
  const auto f1 = udpPackets(kDroneNavdata, kClient, n1, 100);
  const auto f2 = udpPackets(kDroneNavdata, kClient, n2, 101);
  auto c = readAll(captureOf({f1[0], f2[1], f2[0], f1[1]}));
  ASSERT_TRUE(c.errors.empty());
  ASSERT_EQ(c.datagrams.size(), 2u);
  EXPECT_EQ(udpPayload(c.datagrams[0]), n2);
  EXPECT_EQ(udpPayload(c.datagrams[1]), n1);
}

// ----- link types --------------------------------------------------------------------------------------------

class LinkTypes : public ::testing::TestWithParam<LinkType> {};

TEST_P(LinkTypes, FragmentedNavdataThroughEveryLinkLayer) {
  const auto navdata = patternBytes(2120, 8);
  auto f = udpPackets(kDroneNavdata, kClient, navdata, 5);
  std::reverse(f.begin(), f.end());
  auto reader = CaptureReader::openMemory(captureOf(f, GetParam()));
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_EQ(reader.value().linkType(), GetParam());
  expectOneUdpDatagram(readAll(reader.value()), navdata);
}

INSTANTIATE_TEST_SUITE_P(Pcap, LinkTypes,
                         ::testing::Values(LinkType::kEthernet, LinkType::kLinuxSll, LinkType::kLinuxSll2,
                                           LinkType::kRaw, LinkType::kIpv4, LinkType::kNull, LinkType::kLoop),
                         [](const ::testing::TestParamInfo<LinkType>& info) {
                           switch (info.param) {
                             case LinkType::kEthernet: return std::string("Ethernet");
                             case LinkType::kLinuxSll: return std::string("LinuxSll");
                             case LinkType::kLinuxSll2: return std::string("LinuxSll2");
                             case LinkType::kRaw: return std::string("Raw");
                             case LinkType::kIpv4: return std::string("Ipv4");
                             case LinkType::kNull: return std::string("Null");
                             case LinkType::kLoop: return std::string("Loop");
                           }
                           return std::string("unknown");
                         });

TEST(Pcap, HandWrittenLinuxSllFrame) {
  // tcpdump -i any: a 16-byte cooked header, protocol at offset 14.
  const auto ip = udpPackets(kDroneNavdata, kClient, kBootstrap, 3)[0];
  std::vector<std::uint8_t> frame = {0, 0, 0, 1, 0, 6, 2, 0, 0, 0, 0, 1, 0, 0, 0x08, 0x00};
  frame.insert(frame.end(), ip.begin(), ip.end());
  PcapWriter w = PcapWriter::inMemory(LinkType::kLinuxSll);
  ASSERT_TRUE(w.writeRecord(1.0, frame).ok());
  expectOneUdpDatagram(readAll(w.bytes()), kBootstrap);
}

TEST(Pcap, VlanTaggedEthernet) {
  const auto ip = udpPackets(kDroneNavdata, kClient, kBootstrap, 3)[0];
  std::vector<std::uint8_t> frame(12, 0xaa);
  for (std::uint8_t b : {0x81, 0x00, 0x00, 0x05, 0x08, 0x00}) frame.push_back(b);
  frame.insert(frame.end(), ip.begin(), ip.end());
  PcapWriter w = PcapWriter::inMemory(LinkType::kEthernet);
  ASSERT_TRUE(w.writeRecord(1.0, frame).ok());
  expectOneUdpDatagram(readAll(w.bytes()), kBootstrap);
}

TEST(Pcap, NonIpv4RecordsAreSkipped) {
  PcapWriter w = PcapWriter::inMemory(LinkType::kEthernet);
  std::vector<std::uint8_t> arp(12, 0xff);
  arp.push_back(0x08);
  arp.push_back(0x06);
  arp.resize(60, 0);
  ASSERT_TRUE(w.writeRecord(1.0, arp).ok());
  ASSERT_TRUE(w.writeIpv4(2.0, udpPackets(kDroneNavdata, kClient, kBootstrap, 3)[0]).ok());
  auto reader = CaptureReader::openMemory(w.bytes());
  ASSERT_TRUE(reader.ok());
  auto c = readAll(reader.value());
  expectOneUdpDatagram(c, kBootstrap);
  EXPECT_EQ(reader.value().stats().non_ipv4, 1u);
  EXPECT_EQ(c.datagrams[0].record, 2u);
}

TEST(Pcap, EthernetPaddingIsIgnored) {
  // A short IP packet in a minimum-size (60-byte) Ethernet frame: the total length bounds the payload.
  auto frame = wrapLinkLayer(LinkType::kEthernet, udpPackets(kDroneNavdata, kClient, {1, 0, 0, 0}, 3)[0]);
  frame.resize(60, 0xee);
  PcapWriter w = PcapWriter::inMemory(LinkType::kEthernet);
  ASSERT_TRUE(w.writeRecord(1.0, frame).ok());
  expectOneUdpDatagram(readAll(w.bytes()), std::vector<std::uint8_t>({1, 0, 0, 0}));
}

// ----- damaged records and files -----------------------------------------------------------------------------

TEST(Pcap, SnapLengthCutIsAnErrorNamingTheRecord) {
  const auto navdata = patternBytes(1000, 9);
  const auto ip = udpPackets(kDroneNavdata, kClient, navdata, 3)[0];
  auto frame = wrapLinkLayer(LinkType::kEthernet, ip);
  PcapWriter w = PcapWriter::inMemory(LinkType::kEthernet);
  ASSERT_TRUE(w.writeRecord(1.0, frame.data(), 96, frame.size()).ok());  // tcpdump -s 96
  ASSERT_TRUE(w.writeIpv4(2.0, udpPackets(kDroneNavdata, kClient, kBootstrap, 4)[0]).ok());
  auto c = readAll(w.bytes());
  ASSERT_EQ(c.errors.size(), 1u);
  EXPECT_EQ(c.errors[0].code, PacketErrorCode::kTruncated);
  EXPECT_EQ(c.errors[0].record, 1u);
  EXPECT_EQ(c.errors[0].offset, 14u + 2);  // the total length field
  EXPECT_NE(c.errors[0].message.find("snap length"), std::string::npos) << c.errors[0].message;
  ASSERT_EQ(c.datagrams.size(), 1u);  // the next record is still read
}

TEST(Pcap, MalformedIpHeadersAreTypedErrors) {
  auto ip = udpPackets(kDroneNavdata, kClient, kBootstrap, 3)[0];
  auto bad_version = ip;
  bad_version[0] = 0x65;
  auto bad_ihl = ip;
  bad_ihl[0] = 0x44;
  auto bad_total = ip;
  bad_total[2] = 0;
  bad_total[3] = 10;
  auto bad_udp = ip;
  bad_udp[20 + 4] = 0;
  bad_udp[20 + 5] = 4;  // UDP length 4 < 8
  auto c = readAll(captureOf({bad_version, bad_ihl, bad_total, ip}));
  ASSERT_EQ(c.errors.size(), 3u);
  EXPECT_EQ(c.errors[0].code, PacketErrorCode::kBadIpVersion);
  EXPECT_EQ(c.errors[1].code, PacketErrorCode::kBadIpHeaderLength);
  EXPECT_EQ(c.errors[2].code, PacketErrorCode::kBadIpTotalLength);
  EXPECT_EQ(c.errors[2].record, 3u);
  ASSERT_EQ(c.datagrams.size(), 1u);

  auto d = readAll(captureOf({bad_udp}));
  ASSERT_EQ(d.datagrams.size(), 1u);  // IPv4 is fine; the UDP parse says what is wrong
  auto u = parseUdp(d.datagrams[0].source, d.datagrams[0].destination, d.datagrams[0].payload.data(),
                    d.datagrams[0].payload.size());
  ASSERT_FALSE(u.ok());
  EXPECT_EQ(u.error().code, PacketErrorCode::kBadUdpLength);
  EXPECT_EQ(u.error().offset, 4u);
}

TEST(Pcap, TruncatedFileIsAFatalErrorAtTheLastRecord) {
  auto bytes = captureOf({udpPackets(kDroneNavdata, kClient, kBootstrap, 1)[0],
                          udpPackets(kDroneNavdata, kClient, kBootstrap, 2)[0]});
  const std::size_t record_size = 16 + 14 + 20 + 8 + kBootstrap.size();
  bytes.resize(bytes.size() - 10);  // cut the second record short
  auto c = readAll(bytes);
  ASSERT_EQ(c.datagrams.size(), 1u);
  ASSERT_EQ(c.errors.size(), 1u);
  EXPECT_TRUE(c.errors[0].fatal);
  EXPECT_EQ(c.errors[0].code, PacketErrorCode::kCaptureFile);
  EXPECT_EQ(c.errors[0].record, 2u);
  EXPECT_EQ(c.errors[0].file_offset, 24u + record_size);
  EXPECT_NE(c.errors[0].message.find("pcap record 2"), std::string::npos) << c.errors[0].message;
}

// ----- TCP through a capture ---------------------------------------------------------------------------------

TEST(Pcap, TcpVideoStreamWithReorderingRetransmissionAndAGap) {
  const auto stream = patternBytes(6000, 10);
  const std::uint32_t isn = 0xfffff000u;  // wraps around 2^32 inside the stream
  auto seg = [&](std::size_t from, std::size_t n, std::uint8_t flags = kTcpAck | kTcpPsh) {
    return tcpPacket(kDroneVideo, kClient, isn + 1 + static_cast<std::uint32_t>(from), flags,
                     std::vector<std::uint8_t>(stream.begin() + static_cast<long>(from),
                                               stream.begin() + static_cast<long>(from + n)));
  };
  std::vector<std::vector<std::uint8_t>> packets = {
      tcpPacket(kDroneVideo, kClient, isn, kTcpSyn | kTcpAck, {}),
      seg(0, 1000),
      seg(2000, 1000),   // ahead of a hole
      seg(1000, 1000),   // fills it
      seg(500, 1000),    // retransmission overlapping delivered bytes
      seg(4000, 1000),   // 3000..4000 never captured: a gap at the end
      seg(5000, 1000, kTcpAck | kTcpFin),
      tcpPacket(kClient, kDroneVideo, 1, kTcpAck, {}),  // the other direction
  };
  auto c = readAll(captureOf(packets));
  ASSERT_TRUE(c.errors.empty());
  ASSERT_EQ(c.datagrams.size(), packets.size());

  TcpReassembler tcp;
  std::vector<TcpStreamEvent> events;
  for (const auto& d : c.datagrams) {
    auto s = parseTcp(d.source, d.destination, d.payload.data(), d.payload.size());
    ASSERT_TRUE(s.ok()) << s.error().message;
    if (s.value().source != kDroneVideo) continue;
    tcp.push(s.value(), d.timestamp, events, d.record);
  }
  tcp.flush(events);

  std::vector<std::uint8_t> got;
  std::uint64_t gap_at = 0, gap_len = 0;
  bool opened = false, closed = false;
  for (const auto& e : events) {
    switch (e.type) {
      case TcpEventType::kOpen: opened = e.syn_seen; break;
      case TcpEventType::kData:
        EXPECT_EQ(e.stream_offset, got.size() + gap_len);
        got.insert(got.end(), e.data.begin(), e.data.end());
        break;
      case TcpEventType::kGap:
        gap_at = e.stream_offset;
        gap_len = e.gap_length;
        break;
      case TcpEventType::kClose:
        closed = true;
        EXPECT_EQ(e.stream_offset, 6000u);
        break;
      case TcpEventType::kReset: ADD_FAILURE() << "unexpected reset"; break;
    }
  }
  EXPECT_TRUE(opened);
  EXPECT_TRUE(closed);
  EXPECT_EQ(gap_at, 3000u);
  EXPECT_EQ(gap_len, 1000u);
  std::vector<std::uint8_t> expected(stream.begin(), stream.begin() + 3000);
  expected.insert(expected.end(), stream.begin() + 4000, stream.end());
  EXPECT_EQ(got, expected);
  EXPECT_EQ(tcp.stats().retransmitted_bytes, 1000u);  // all of 500..1500 had been delivered
}

TEST(Pcap, NextUdpGivesEndpointsPayloadAndTime) {
  const auto navdata = patternBytes(2120, 11);
  auto packets = udpPackets(kDroneNavdata, kClient, navdata, 21);
  packets.insert(packets.begin(), tcpPacket(kDroneVideo, kClient, 1, kTcpAck, patternBytes(10, 12)));
  auto bad_udp = udpPackets(kDroneNavdata, kClient, kBootstrap, 22)[0];
  bad_udp[20 + 4] = 0x7f;  // UDP length far beyond the datagram
  packets.push_back(bad_udp);
  packets.push_back(udpPackets(kClient, kDroneNavdata, {1, 0, 0, 0}, 23)[0]);
  auto reader = CaptureReader::openMemory(captureOf(packets, LinkType::kEthernet, 100.0));
  ASSERT_TRUE(reader.ok());

  auto first = reader.value().nextUdp();
  ASSERT_TRUE(first.ok()) << first.error().message;
  ASSERT_TRUE(first.value().has_value());
  EXPECT_EQ(first.value()->source, kDroneNavdata);
  EXPECT_EQ(first.value()->destination, kClient);
  EXPECT_EQ(first.value()->payload, navdata);
  EXPECT_EQ(first.value()->fragments, 2u);
  EXPECT_EQ(first.value()->record, 3u);
  EXPECT_NEAR(first.value()->timestamp, 100.002, 1e-6);

  auto bad = reader.value().nextUdp();
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, PacketErrorCode::kBadUdpLength);
  EXPECT_EQ(bad.error().record, 4u);
  EXPECT_FALSE(bad.error().fatal);
  EXPECT_NE(bad.error().message.find("pcap record 4"), std::string::npos) << bad.error().message;

  auto trigger = reader.value().nextUdp();
  ASSERT_TRUE(trigger.ok());
  ASSERT_TRUE(trigger.value().has_value());
  EXPECT_EQ(trigger.value()->payload, (std::vector<std::uint8_t>{1, 0, 0, 0}));
  auto end = reader.value().nextUdp();
  ASSERT_TRUE(end.ok());
  EXPECT_FALSE(end.value().has_value());
}
