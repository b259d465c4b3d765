// navdata_dump: decodes AR.Drone 2.0 navdata and prints one JSON object per packet.
//
// Input: a file of raw packets back to back (split by walking the options to the checksum option), a pcap
// capture (UDP from the drone's navdata port, IPv4 fragments reassembled), or a live drone (sends the navdata
// trigger, and with --configure the CONFIG/ACK handshake). Every field is printed in raw wire units and, where
// the field has a physical unit, in SI units converted by core/protocol/units.h.
//
// Malformed packets are reported on stderr with their byte offset and the tool goes on with the next packet;
// the exit status is then 2 (--strict stops at the first one).
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "cli_args.h"
#include "ardrone_nav/core/net/endpoint.h"
#include "ardrone_nav/core/net/pcap_reader.h"
#include "ardrone_nav/core/net/socket.h"
#include "ardrone_nav/core/protocol/at_commands.h"
#include "ardrone_nav/core/protocol/navdata.h"
#include "ardrone_nav/core/protocol/navdata_options.h"
#include "ardrone_nav/core/protocol/units.h"
#include "ardrone_nav/core/util/byte_io.h"
#include "ardrone_nav/core/util/json_writer.h"

using namespace ardrone_nav::core;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;    // usage, unreadable input, network, timeout
constexpr int kExitMalformed = 2;  // some input could not be decoded

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

void printUsage() {
  std::fputs(
      "usage: navdata_dump FILE                      decode raw navdata packets stored back to back\n"
      "       navdata_dump --pcap FILE [--port N]    decode UDP navdata from a capture (source port N, 5554)\n"
      "       navdata_dump --live ADDR [--port N] [--at-port N] [--configure demo|full]\n"
      "                                              decode navdata from a drone (navdata 5554, AT 5556)\n"
      "options:\n"
      "  --count N          stop after N packets\n"
      "  --timeout S        live: give up after S seconds (the run time when no --count is given)\n"
      "  --strict           stop at the first malformed packet\n"
      "  --configure MODE   live only: also send AT*CONFIG general:navdata_demo TRUE (demo) or FALSE (full)\n"
      "                     and the ACK handshake; without it only the trigger 01 00 00 00 is sent\n"
      "  -h, --help         this text\n"
      "FILE may be - for standard input.\n"
      "Output: one JSON object per line and packet: where it came from, the header, the state bits by name,\n"
      "and every decoded option with all its fields in wire units (\"raw\") and, for fields with a physical unit,\n"
      "in SI units (\"si\": rad, m, m/s, m/s^2, rad/s, s; field names carry the unit).\n"
      "Exit status: 0 all input decoded; 1 bad usage, unreadable input, network failure or timeout;\n"
      "2 malformed input (each bad packet is reported on stderr with its byte offset).\n",
      stdout);
}

struct Options {
  std::string file;
  std::string pcap;
  std::string live;
  std::uint16_t port = 5554;
  std::uint16_t at_port = 5556;
  std::optional<bool> configure_demo;  // set by --configure
  std::optional<std::uint64_t> count;
  std::optional<double> timeout;
  bool strict = false;
};

using ardrone_nav::tools::parseUnsigned;

// Parses argv; returns an exit code when the tool should stop right away (help, usage error).
std::optional<int> parseArgs(int argc, char** argv, Options& o) {
  auto fail = [](const std::string& msg) {
    std::fprintf(stderr, "navdata_dump: %s (see --help)\n", msg.c_str());
    return std::optional<int>(kExitFailure);
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (a == "-h" || a == "--help") {
      printUsage();
      return kExitOk;
    } else if (a == "--pcap") {
      const char* v = next();
      if (!v) return fail("--pcap needs a file");
      o.pcap = v;
    } else if (a == "--live") {
      const char* v = next();
      if (!v) return fail("--live needs an address");
      o.live = v;
    } else if (a == "--port" || a == "--at-port") {
      const char* v = next();
      std::uint64_t n = 0;
      if (!v || !parseUnsigned(v, 65535, n) || n == 0) return fail(a + " needs a port number 1..65535");
      (a == "--port" ? o.port : o.at_port) = static_cast<std::uint16_t>(n);
    } else if (a == "--configure") {
      const char* v = next();
      if (v && std::string(v) == "demo") {
        o.configure_demo = true;
      } else if (v && std::string(v) == "full") {
        o.configure_demo = false;
      } else {
        return fail("--configure needs demo or full");
      }
    } else if (a == "--count") {
      const char* v = next();
      std::uint64_t n = 0;
      if (!v || !parseUnsigned(v, UINT64_MAX / 10, n) || n == 0) return fail("--count needs a positive integer");
      o.count = n;
    } else if (a == "--timeout") {
      const char* v = next();
      char* end = nullptr;
      const double s = v ? std::strtod(v, &end) : 0.0;
      if (!v || end == v || *end != '\0' || !(s > 0.0) || s > 1e9) return fail("--timeout needs a positive number");
      o.timeout = s;
    } else if (a == "--strict") {
      o.strict = true;
    } else if (!a.empty() && a[0] == '-' && a != "-") {
      return fail("unknown option " + a);
    } else {
      if (!o.file.empty()) return fail("more than one input file");
      o.file = a;
    }
  }
  const int modes = !o.file.empty() + !o.pcap.empty() + !o.live.empty();
  if (modes != 1) return fail("give exactly one of FILE, --pcap FILE, --live ADDR");
  if (o.configure_demo && o.live.empty()) return fail("--configure is for --live only");
  return std::nullopt;
}

// ----- JSON of a packet --------------------------------------------------------------------------------------

template <typename T>
void writeNumber(JsonWriter& w, const T& v) {
  if constexpr (std::is_floating_point<T>::value) {
    w.value(static_cast<double>(v));
  } else if constexpr (std::is_signed<T>::value) {
    w.value(static_cast<std::int64_t>(v));
  } else {
    w.value(static_cast<std::uint64_t>(v));
  }
}

// A field as JSON: a number, or a (nested) array of numbers.
template <typename T>
void writeField(JsonWriter& w, const T& v) {
  if constexpr (std::is_arithmetic<T>::value) {
    writeNumber(w, v);
  } else {
    w.beginArray();
    for (const auto& e : v) writeField(w, e);
    w.endArray();
  }
}

// How a field's wire unit becomes SI, with the conversions of units.h only.
enum class SiKind { kMillidegrees, kDegrees, kMillimetres, kMmPerSecond, kMilliG, kDegreesPerSecond, kClock,
                    kMetresPerSecond, kRadians, kMetres };

struct SiField {
  NavdataTag tag;
  const char* field;
  SiKind kind;
};

// Fields with a physical unit (the units documented in navdata_options.h). Counters, flags and LSB readings
// have no SI form and appear only in "raw".
constexpr SiField kSiFields[] = {
    {NavdataTag::Demo, "theta", SiKind::kMillidegrees},
    {NavdataTag::Demo, "phi", SiKind::kMillidegrees},
    {NavdataTag::Demo, "psi", SiKind::kMillidegrees},
    {NavdataTag::Demo, "altitude", SiKind::kMillimetres},
    {NavdataTag::Demo, "vx", SiKind::kMmPerSecond},
    {NavdataTag::Demo, "vy", SiKind::kMmPerSecond},
    {NavdataTag::Demo, "vz", SiKind::kMmPerSecond},
    {NavdataTag::Time, "time", SiKind::kClock},
    {NavdataTag::RawMeasures, "alt_temp_raw", SiKind::kMillimetres},
    {NavdataTag::PhysMeasures, "phys_accs", SiKind::kMilliG},
    {NavdataTag::PhysMeasures, "phys_gyros", SiKind::kDegreesPerSecond},
    {NavdataTag::EulerAngles, "theta_a", SiKind::kMillidegrees},
    {NavdataTag::EulerAngles, "phi_a", SiKind::kMillidegrees},
    {NavdataTag::References, "ref_theta", SiKind::kMillidegrees},
    {NavdataTag::References, "ref_phi", SiKind::kMillidegrees},
    {NavdataTag::Trims, "euler_angles_trim_theta", SiKind::kMillidegrees},
    {NavdataTag::Trims, "euler_angles_trim_phi", SiKind::kMillidegrees},
    {NavdataTag::Altitude, "altitude_vision", SiKind::kMillimetres},
    {NavdataTag::Altitude, "altitude_vz", SiKind::kMmPerSecond},
    {NavdataTag::Altitude, "altitude_ref", SiKind::kMillimetres},
    {NavdataTag::Altitude, "altitude_raw", SiKind::kMillimetres},
    {NavdataTag::Vision, "theta_capture", SiKind::kMillidegrees},
    {NavdataTag::Vision, "phi_capture", SiKind::kMillidegrees},
    {NavdataTag::Vision, "psi_capture", SiKind::kMillidegrees},
    {NavdataTag::Vision, "altitude_capture", SiKind::kMillimetres},
    {NavdataTag::Vision, "time_capture", SiKind::kClock},
    {NavdataTag::Vision, "body_v", SiKind::kMmPerSecond},
    {NavdataTag::VisionDetect, "orientation_angle", SiKind::kDegrees},
    {NavdataTag::Magneto, "heading_unwrapped", SiKind::kDegrees},
    {NavdataTag::Magneto, "heading_gyro_unwrapped", SiKind::kDegrees},
    {NavdataTag::Magneto, "heading_fusion_unwrapped", SiKind::kDegrees},
    {NavdataTag::WindSpeed, "wind_speed", SiKind::kMetresPerSecond},
    {NavdataTag::WindSpeed, "wind_angle", SiKind::kRadians},
    {NavdataTag::Gps, "elevation", SiKind::kMetres},
    {NavdataTag::Gps, "speed", SiKind::kMetresPerSecond},
};

const SiField* siFieldOf(NavdataTag tag, const char* name) {
  for (const auto& f : kSiFields) {
    if (f.tag == tag && std::strcmp(f.field, name) == 0) return &f;
  }
  return nullptr;
}

const char* siSuffix(SiKind kind) {
  switch (kind) {
    case SiKind::kMillidegrees:
    case SiKind::kDegrees:
    case SiKind::kRadians: return "_rad";
    case SiKind::kMillimetres:
    case SiKind::kMetres: return "_m";
    case SiKind::kMmPerSecond:
    case SiKind::kMetresPerSecond: return "_m_s";
    case SiKind::kMilliG: return "_m_s2";
    case SiKind::kDegreesPerSecond: return "_rad_s";
    case SiKind::kClock: return "_s";
  }
  return "";
}

double toSi(SiKind kind, double v) {
  switch (kind) {
    case SiKind::kMillidegrees: return millidegreesToRadians(v);
    case SiKind::kDegrees: return degreesToRadians(v);
    case SiKind::kMillimetres: return millimetresToMetres(v);
    case SiKind::kMmPerSecond: return mmPerSecondToMetresPerSecond(v);
    case SiKind::kMilliG: return milliGToMetresPerSecondSquared(v);
    case SiKind::kDegreesPerSecond: return degreesPerSecondToRadiansPerSecond(v);
    case SiKind::kMetresPerSecond:
    case SiKind::kRadians:
    case SiKind::kMetres: return v;  // already SI
    case SiKind::kClock: return v;   // handled by writeSi (the clock word is not a scalar unit)
  }
  return v;
}

template <typename T>
void writeSi(JsonWriter& w, SiKind kind, const T& v) {
  if constexpr (std::is_arithmetic<T>::value) {
    if (kind == SiKind::kClock) {
      w.value(navdataTimeToSeconds(static_cast<std::uint32_t>(v)));
    } else {
      w.value(toSi(kind, static_cast<double>(v)));
    }
  } else {
    w.beginArray();
    for (const auto& e : v) writeSi(w, kind, e);
    w.endArray();
  }
}

const char* ctrlStateName(std::uint16_t major) {
  static const char* kNames[] = {"default", "init",       "landed",           "flying",  "hovering",
                                 "test",    "taking_off", "go_to_fix_point", "landing", "looping"};
  return major < std::size(kNames) ? kNames[major] : "unknown";
}

template <typename Option>
void writeOption(JsonWriter& w, const Option& option) {
  constexpr NavdataTag tag = Option::kTag;
  w.key(navdataTagName(static_cast<std::uint16_t>(tag))).beginObject();
  w.member("tag", static_cast<unsigned>(tag));
  w.key("raw").beginObject();
  Option::visitFields([&](const char* name, const auto& field) {
    w.key(name);
    writeField(w, field);
  }, option);
  w.endObject();
  w.key("si").beginObject();
  Option::visitFields([&](const char* name, const auto& field) {
    if (const SiField* si = siFieldOf(tag, name)) {
      w.key(std::string(name) + siSuffix(si->kind));
      writeSi(w, si->kind, field);
    }
  }, option);
  w.endObject();
  // What the raw words mean, where a word packs several things or a convention applies.
  if constexpr (std::is_same<Option, NavdataDemo>::value) {
    const std::uint16_t major = navdataCtrlMajor(option.ctrl_state);
    w.key("derived").beginObject();
    w.member("ctrl_state_major", static_cast<unsigned>(major));
    w.member("ctrl_state_minor", static_cast<unsigned>(navdataCtrlMinor(option.ctrl_state)));
    w.member("ctrl_state_name", ctrlStateName(major));
    const auto rot = autonomyRotationDegrees(option);
    const auto vel = autonomyVelocityMmPerSecond(option);
    w.key("ardrone_autonomy").beginObject();
    w.member("rotX", rot[0]).member("rotY", rot[1]).member("rotZ", rot[2]);
    w.member("vx", vel[0]).member("vy", vel[1]).member("vz", vel[2]);
    w.member("altd", static_cast<std::int64_t>(autonomyAltitudeMillimetres(option)));
    w.member("state", static_cast<std::uint64_t>(autonomyState(option)));
    w.endObject();
    w.endObject();
  } else if constexpr (std::is_same<Option, NavdataTime>::value) {
    w.key("derived").beginObject();
    w.member("seconds", static_cast<std::uint64_t>(navdataTimeSeconds(option.time)));
    w.member("microseconds", static_cast<std::uint64_t>(navdataTimeMicroseconds(option.time)));
    w.endObject();
  } else if constexpr (std::is_same<Option, NavdataPhysMeasures>::value) {
    const auto acc = autonomyAccelerationG(option);
    w.key("derived").beginObject().key("ardrone_autonomy").beginObject();
    w.member("ax", acc[0]).member("ay", acc[1]).member("az", acc[2]);
    w.endObject().endObject();
  }
  w.endObject();
}

void writeTagList(JsonWriter& w, const char* key, std::uint32_t mask) {
  w.key(key).beginArray();
  for (unsigned t = 0; t < kNavdataNumTags; ++t) {
    if (mask & (1u << t)) w.value(navdataTagName(static_cast<std::uint16_t>(t)));
  }
  w.endArray();
}

/// Where a packet came from, for the JSON and for error messages.
struct Origin {
  enum class Kind { kFile, kPcap, kLive } kind = Kind::kFile;
  std::string name;              // file name or drone address
  std::uint64_t offset = 0;      // kFile: the packet's byte offset in the file
  std::size_t record = 0;        // kPcap: record number of the (last) fragment
  std::size_t fragments = 1;     // kPcap
  double timestamp = 0.0;        // kPcap: capture time; kLive: receive time (Unix seconds)
  Endpoint source, destination;  // kPcap, kLive
};

void writePacket(JsonWriter& w, std::uint64_t index, const Origin& origin, std::size_t size,
                 const NavdataPacket& p) {
  w.beginObject();
  w.member("index", index);
  w.key("source").beginObject();
  switch (origin.kind) {
    case Origin::Kind::kFile:
      w.member("file", origin.name).member("offset", origin.offset);
      break;
    case Origin::Kind::kPcap:
      w.member("pcap", origin.name).member("record", origin.record).member("timestamp", origin.timestamp);
      w.member("src", origin.source.toString()).member("dst", origin.destination.toString());
      w.member("ip_fragments", origin.fragments);
      break;
    case Origin::Kind::kLive:
      w.member("live", origin.name).member("from", origin.source.toString());
      w.member("receive_time", origin.timestamp);
      break;
  }
  w.endObject();
  w.member("size", size);
  w.key("header").beginObject();
  w.member("magic", kNavdataMagic);
  w.member("ardrone_state", p.ardrone_state);
  char hex[16];
  std::snprintf(hex, sizeof hex, "0x%08x", static_cast<unsigned>(p.ardrone_state));
  w.member("ardrone_state_hex", hex);
  w.member("sequence", p.sequence);
  w.member("vision_defined", p.vision_defined);
  w.endObject();
  w.key("state").beginObject();
  for (unsigned bit = 0; bit < 32; ++bit) w.member(navdataStateBitName(bit), ((p.ardrone_state >> bit) & 1u) != 0);
  w.endObject();
  w.key("checksum").beginObject();
  w.member("value", p.checksum).member("offset", p.checksum_offset);
  w.endObject();
  writeTagList(w, "present", p.present);
  writeTagList(w, "oversized", p.oversized);
  writeTagList(w, "undersized", p.undersized);
  w.member("unknown_options", p.unknown_options);
  w.member("trailing_bytes", p.trailing_bytes);
  w.key("options").beginObject();
  forEachNavdataOption(p, [&](const auto& option) {
    using Option = std::decay_t<decltype(option)>;
    if (p.has(Option::kTag)) writeOption(w, option);
  });
  w.endObject();
  w.endObject();
}

// ----- the dumper: decodes, prints, reports ------------------------------------------------------------------

class Dumper {
 public:
  explicit Dumper(const Options& o) : options_(o) {}

  /// Decodes and prints one packet; false when the tool must stop (--strict after an error, or --count reached).
  bool packet(const std::uint8_t* data, std::size_t size, const Origin& origin, bool flush) {
    NavdataPacket p;
    NavdataError e;
    if (!decodeNavdataInto(data, size, p, &e)) {
      reportDecodeError(origin, e);
      return !(options_.strict);
    }
    ++packets_;
    json_.clear();
    writePacket(json_, packets_, origin, size, p);
    std::fwrite(json_.str().data(), 1, json_.str().size(), stdout);
    std::fputc('\n', stdout);
    if (flush) std::fflush(stdout);
    if (std::ferror(stdout)) {  // the reader went away (| head): nothing more to print
      g_stop = true;
      return false;
    }
    last_ = p;
    return !(options_.count && packets_ >= *options_.count);
  }

  /// A problem that is not a decode error of one packet (unsplittable bytes, a damaged capture record).
  bool malformed(const std::string& message) {
    ++errors_;
    std::fprintf(stderr, "navdata_dump: error: %s\n", message.c_str());
    return !options_.strict;
  }

  void warning(const std::string& message) { std::fprintf(stderr, "navdata_dump: warning: %s\n", message.c_str()); }

  std::uint64_t packets() const { return packets_; }
  std::uint64_t errors() const { return errors_; }
  const std::optional<NavdataPacket>& last() const { return last_; }
  bool done() const { return options_.count && packets_ >= *options_.count; }

  int exitCode() const {
    std::fflush(stdout);
    return errors_ > 0 ? kExitMalformed : kExitOk;
  }

 private:
  void reportDecodeError(const Origin& origin, const NavdataError& e) {
    char where[256];
    switch (origin.kind) {
      case Origin::Kind::kFile:
        std::snprintf(where, sizeof where, "%s: byte offset %llu (byte %zu of the packet at offset %llu)",
                      origin.name.c_str(), static_cast<unsigned long long>(origin.offset + e.offset), e.offset,
                      static_cast<unsigned long long>(origin.offset));
        break;
      case Origin::Kind::kPcap:
        std::snprintf(where, sizeof where, "%s: pcap record %zu, UDP %s -> %s, navdata byte %zu", origin.name.c_str(),
                      origin.record, origin.source.toString().c_str(), origin.destination.toString().c_str(), e.offset);
        break;
      case Origin::Kind::kLive:
        std::snprintf(where, sizeof where, "datagram from %s, navdata byte %zu", origin.source.toString().c_str(),
                      e.offset);
        break;
    }
    malformed(std::string(where) + ": " + navdataErrcName(e.code) + ": " + e.message);
  }

  const Options& options_;
  JsonWriter json_;
  std::uint64_t packets_ = 0;
  std::uint64_t errors_ = 0;
  std::optional<NavdataPacket> last_;
};

// ----- (a) raw file ------------------------------------------------------------------------------------------

bool readWholeFile(const std::string& path, std::vector<std::uint8_t>& out, std::string& error) {
  if (path == "-") {
    std::vector<std::uint8_t> buf(1 << 16);
    std::size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), stdin)) > 0) out.insert(out.end(), buf.begin(), buf.begin() + n);
    if (std::ferror(stdin)) {
      error = "cannot read standard input";
      return false;
    }
    return true;
  }
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    error = "cannot open " + path + ": " + std::strerror(errno);
    return false;
  }
  out.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  if (f.bad()) {
    error = "cannot read " + path;
    return false;
  }
  return true;
}

// The next occurrence of the header word at or after `from`, or size.
std::size_t findMagic(const std::vector<std::uint8_t>& d, std::size_t from) {
  for (std::size_t i = from; i + 4 <= d.size(); ++i) {
    if (loadLE<std::uint32_t>(d.data() + i) == kNavdataMagic) return i;
  }
  return d.size();
}

// The extent of the packet starting at `pos` (whose magic has been checked): walk the options by size to the
// checksum option. When the walk breaks (a size below 4), the packet is taken to run to the next header word,
// and the decoder then names the bad option.
std::size_t packetEnd(const std::vector<std::uint8_t>& d, std::size_t pos) {
  std::size_t at = pos + kNavdataHeaderSize;
  while (at + kNavdataOptionHeaderSize <= d.size()) {
    const auto tag = loadLE<std::uint16_t>(d.data() + at);
    const auto size = loadLE<std::uint16_t>(d.data() + at + 2);
    if (size < kNavdataOptionHeaderSize) return findMagic(d, at);
    if (tag == static_cast<std::uint16_t>(NavdataTag::Checksum)) return std::min(d.size(), at + size);
    at += size;
  }
  return d.size();  // no checksum option before the end: the decoder reports the overrun or the missing checksum
}

int dumpFile(const Options& o, Dumper& dumper) {
  std::vector<std::uint8_t> d;
  std::string error;
  if (!readWholeFile(o.file, d, error)) {
    std::fprintf(stderr, "navdata_dump: %s\n", error.c_str());
    return kExitFailure;
  }
  const std::string name = o.file == "-" ? "(stdin)" : o.file;
  if (d.empty()) {
    dumper.malformed(name + ": the file is empty");
    return dumper.exitCode();
  }
  std::size_t pos = 0;
  while (pos < d.size()) {
    if (d.size() - pos < kNavdataHeaderSize) {
      dumper.malformed(name + ": byte offset " + std::to_string(pos) + ": too_short: " +
                       std::to_string(d.size() - pos) + " bytes at the end cannot hold a 16-byte navdata header");
      break;
    }
    if (loadLE<std::uint32_t>(d.data() + pos) != kNavdataMagic) {
      const std::size_t next = findMagic(d, pos + 1);
      char magic[16];
      std::snprintf(magic, sizeof magic, "0x%08x", static_cast<unsigned>(loadLE<std::uint32_t>(d.data() + pos)));
      const bool go_on = dumper.malformed(name + ": byte offset " + std::to_string(pos) + ": bad_magic: header word " +
                                          magic + " is not 0x55667788; skipped " + std::to_string(next - pos) +
                                          " bytes to the next header word");
      if (!go_on) break;
      pos = next;
      continue;
    }
    const std::size_t end = packetEnd(d, pos);
    Origin origin;
    origin.kind = Origin::Kind::kFile;
    origin.name = name;
    origin.offset = pos;
    if (!dumper.packet(d.data() + pos, end - pos, origin, false) || g_stop) break;
    pos = end;
  }
  return dumper.exitCode();
}

// ----- (b) pcap ----------------------------------------------------------------------------------------------

int dumpPcap(const Options& o, Dumper& dumper) {
  auto reader = CaptureReader::open(o.pcap);
  if (!reader.ok()) {
    std::fprintf(stderr, "navdata_dump: %s\n", reader.error().message.c_str());
    return kExitFailure;
  }
  CaptureReader& capture = reader.value();
  std::uint64_t matched = 0;
  for (;;) {
    if (g_stop) break;
    auto next = capture.nextUdp();
    if (!next.ok()) {
      if (!dumper.malformed(o.pcap + ": " + next.error().message) || next.error().fatal) break;
      continue;
    }
    if (!next.value()) break;
    const CapturedUdpDatagram& d = *next.value();
    if (d.source.port != o.port) continue;
    ++matched;
    Origin origin;
    origin.kind = Origin::Kind::kPcap;
    origin.name = o.pcap;
    origin.record = d.record;
    origin.fragments = d.fragments;
    origin.timestamp = d.timestamp;
    origin.source = d.source;
    origin.destination = d.destination;
    if (!dumper.packet(d.payload.data(), d.payload.size(), origin, false)) break;
  }
  if (capture.pendingDatagrams() > 0 && !dumper.done()) {
    dumper.warning(o.pcap + ": " + std::to_string(capture.pendingDatagrams()) +
                   " IPv4 datagram(s) left incomplete at the end of the capture (fragments missing)");
  }
  if (matched == 0 && dumper.errors() == 0) {
    dumper.warning(o.pcap + ": no UDP datagram from source port " + std::to_string(o.port) + " in " +
                   std::to_string(capture.stats().records) + " records");
  }
  return dumper.exitCode();
}

// ----- (c) live ----------------------------------------------------------------------------------------------

// The CONFIG handshake of the protocol: CONFIG -> wait for state bit 6 -> CTRL ACK -> wait for bit 6 to clear.
class ConfigHandshake {
 public:
  ConfigHandshake(UdpSocket& socket, Endpoint at, bool demo) : socket_(socket), at_(at), demo_(demo) {}

  /// Moves the handshake on after a packet; returns an error text when the drone does not cooperate.
  std::optional<std::string> onPacket(const NavdataPacket& p, Clock::time_point now) {
    const bool ack = p.state(NavdataState::CommandAck);
    switch (state_) {
      case State::kStart:
        // A stale ACK from an earlier client must be cleared first, or it would pass for ours.
        if (ack) {
          sendAck(now);
          state_ = State::kClearStale;
        } else {
          sendConfig(now);
          state_ = State::kWaitAck;
        }
        break;
      case State::kClearStale:
        if (!ack) {
          sendConfig(now);
          state_ = State::kWaitAck;
        }
        break;
      case State::kWaitAck:
        if (ack) {
          sendAck(now);
          state_ = State::kWaitClear;
        }
        break;
      case State::kWaitClear:
        if (!ack) {
          state_ = State::kDone;
          std::fprintf(stderr, "navdata_dump: the drone acknowledged general:navdata_demo=%s\n",
                       demo_ ? "TRUE" : "FALSE");
        }
        break;
      case State::kDone: break;
    }
    return retryIfStale(now);
  }

  /// Retries after ~500 ms without progress (what clients do); gives up after several attempts.
  std::optional<std::string> retryIfStale(Clock::time_point now) {
    if (state_ == State::kStart || state_ == State::kDone || now - sent_at_ < std::chrono::milliseconds(500)) {
      return std::nullopt;
    }
    if (++retries_ > kMaxRetries) {
      return std::string("the drone did not complete the CONFIG/ACK handshake after ") +
             std::to_string(kMaxRetries) + " retries";
    }
    if (state_ == State::kWaitAck) {
      sendConfig(now);
    } else {
      sendAck(now);
    }
    return std::nullopt;
  }

 private:
  enum class State { kStart, kClearStale, kWaitAck, kWaitClear, kDone };
  static constexpr int kMaxRetries = 10;

  void send(Clock::time_point now) {
    for (std::size_t i = 0; i < encoder_.datagramCount(); ++i) {
      const std::string_view dg = encoder_.datagram(i);
      auto r = socket_.sendTo(at_, dg.data(), dg.size());
      if (!r.ok()) std::fprintf(stderr, "navdata_dump: warning: %s\n", r.error().message.c_str());
    }
    encoder_.clear();
    sent_at_ = now;
  }
  void sendConfig(Clock::time_point now) {
    encoder_.config("general:navdata_demo", demo_ ? "TRUE" : "FALSE");
    send(now);
  }
  void sendAck(Clock::time_point now) {
    encoder_.ctrl(kCtrlAck, 0);
    send(now);
  }

  UdpSocket& socket_;
  Endpoint at_;
  bool demo_;
  AtEncoder encoder_;
  State state_ = State::kStart;
  Clock::time_point sent_at_{};
  int retries_ = 0;
};

int dumpLive(const Options& o, Dumper& dumper) {
  auto address = Endpoint::parseAddress(o.live);
  if (!address.ok()) {
    std::fprintf(stderr, "navdata_dump: --live: %s\n", address.error().message.c_str());
    return kExitFailure;
  }
  const Endpoint drone_navdata(address.value(), o.port);
  const Endpoint drone_at(address.value(), o.at_port);
  auto nav = UdpSocket::bind(Endpoint::any(0));
  auto at = UdpSocket::bind(Endpoint::any(0));
  if (!nav.ok() || !at.ok()) {
    std::fprintf(stderr, "navdata_dump: %s\n", (!nav.ok() ? nav.error() : at.error()).message.c_str());
    return kExitFailure;
  }
  std::optional<ConfigHandshake> handshake;
  if (o.configure_demo) handshake.emplace(at.value(), drone_at, *o.configure_demo);

  static const std::uint8_t kTrigger[4] = {1, 0, 0, 0};
  const auto start = Clock::now();
  const auto deadline = o.timeout ? start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(*o.timeout))
                                  : Clock::time_point::max();
  Clock::time_point last_navdata = start, last_trigger{};
  bool triggered = false;
  std::vector<std::uint8_t> buf(65536);
  std::uint64_t foreign = 0;

  while (!g_stop && !dumper.done()) {
    const auto now = Clock::now();
    if (now >= deadline) break;
    // The drone starts (and restarts after a communication loss) on any datagram to its navdata port.
    if (!triggered || (now - last_navdata > std::chrono::seconds(1) && now - last_trigger > std::chrono::seconds(1))) {
      auto s = nav.value().sendTo(drone_navdata, kTrigger, sizeof kTrigger);
      if (!s.ok()) std::fprintf(stderr, "navdata_dump: warning: %s\n", s.error().message.c_str());
      triggered = true;
      last_trigger = now;
    }
    if (handshake) {
      if (auto failure = handshake->retryIfStale(now)) {
        std::fprintf(stderr, "navdata_dump: %s\n", failure->c_str());
        return kExitFailure;
      }
    }
    const auto wait = std::min<Clock::duration>(std::chrono::milliseconds(100), deadline - now);
    auto r = nav.value().receiveFrom(buf.data(), buf.size(), wait);
    if (!r.ok()) {
      if (r.error().code == NetErrorCode::kTimeout) continue;
      std::fprintf(stderr, "navdata_dump: %s\n", r.error().message.c_str());
      return kExitFailure;
    }
    if (r.value().source != drone_navdata) {
      ++foreign;  // not the drone's navdata socket: not ours to decode
      continue;
    }
    last_navdata = Clock::now();
    Origin origin;
    origin.kind = Origin::Kind::kLive;
    origin.name = o.live;
    origin.source = r.value().source;
    origin.timestamp = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    if (r.value().truncated()) {
      if (!dumper.malformed("datagram from " + r.value().source.toString() + " of " +
                            std::to_string(r.value().original_size) + " bytes is larger than any navdata packet")) {
        break;
      }
      continue;
    }
    const std::uint64_t before = dumper.packets();
    const bool go_on = dumper.packet(buf.data(), r.value().size, origin, true);
    if (handshake && dumper.packets() > before && dumper.last()) {
      if (auto failure = handshake->onPacket(*dumper.last(), last_navdata)) {
        std::fprintf(stderr, "navdata_dump: %s\n", failure->c_str());
        return kExitFailure;
      }
    }
    if (!go_on) break;
  }
  if (foreign > 0) {
    dumper.warning(std::to_string(foreign) + " datagram(s) from other addresses than " + drone_navdata.toString() +
                   " ignored");
  }
  if (o.count && dumper.packets() < *o.count && !g_stop && dumper.errors() == 0) {
    std::fprintf(stderr, "navdata_dump: timed out after %g s with %llu of %llu packets from %s\n",
                 o.timeout.value_or(0.0), static_cast<unsigned long long>(dumper.packets()),
                 static_cast<unsigned long long>(*o.count), drone_navdata.toString().c_str());
    return kExitFailure;
  }
  if (dumper.packets() == 0 && dumper.errors() == 0 && !g_stop) {
    std::fprintf(stderr, "navdata_dump: no navdata from %s\n", drone_navdata.toString().c_str());
    return kExitFailure;
  }
  return dumper.exitCode();
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  if (auto code = parseArgs(argc, argv, options)) return *code;
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::signal(SIGPIPE, SIG_IGN);  // a closed pipe (| head) ends the output, not the process by signal
  Dumper dumper(options);
  if (!options.pcap.empty()) return dumpPcap(options, dumper);
  if (!options.live.empty()) return dumpLive(options, dumper);
  return dumpFile(options, dumper);
}
