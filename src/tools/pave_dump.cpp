// pave_dump: reads the AR.Drone 2.0 video stream (PaVE-framed H.264) and prints one JSON object per frame.
//
// Input: a file holding the raw TCP stream, a pcap capture (TCP from the drone's video port, reassembled per
// connection), or a live drone (TCP connect). With --decode DIR the frames are decoded by the core's H.264
// decoder and written as DIR/frame_%06u.png (by PaVE frame_number).
//
// Bytes that belong to no frame, rejected headers, frames cut short and bytes missing from a capture are
// reported on stderr with their stream offset (and pcap record); the tool goes on and exits with status 2
// (--strict stops at the first).
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli_args.h"
#include "ardrone_nav/core/net/endpoint.h"
#include "ardrone_nav/core/net/packet.h"
#include "ardrone_nav/core/net/pcap_reader.h"
#include "ardrone_nav/core/net/socket.h"
#include "ardrone_nav/core/net/tcp_reassembler.h"
#include "ardrone_nav/core/util/json_writer.h"
#include "ardrone_nav/core/video/h264_decoder.h"
#include "ardrone_nav/core/video/pave.h"

using namespace ardrone_nav::core;
using Clock = std::chrono::steady_clock;

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;    // usage, unreadable input, network, timeout, unwritable output
constexpr int kExitMalformed = 2;  // some input could not be decoded

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

void printUsage() {
  std::fputs(
      "usage: pave_dump FILE                       read a raw video stream (the bytes of TCP 5555)\n"
      "       pave_dump --pcap FILE [--port N]     read the TCP stream(s) from source port N (5555) of a capture\n"
      "       pave_dump --live ADDR [--port N]     connect to a drone's video port N (5555)\n"
      "options:\n"
      "  --count N          stop after N frames\n"
      "  --timeout S        live: give up after S seconds (the run time when no --count is given)\n"
      "  --decode DIR       decode the H.264 frames and write DIR/frame_%06u.png (PaVE frame_number); the\n"
      "                     decoder starts at the first IDR and skips to the next IDR after a gap\n"
      "  --strict           stop at the first problem in the stream\n"
      "  -h, --help         this text\n"
      "FILE may be - for standard input.\n"
      "Output: one JSON object per line and frame: where it came from, its stream offset, every PaVE header\n"
      "field, the NAL units of its payload and, with --decode, what the decoder did with it.\n"
      "Exit status: 0 the whole stream was read; 1 bad usage, unreadable input, network failure, timeout or an\n"
      "unwritable PNG; 2 malformed input (each problem is reported on stderr with its stream offset).\n",
      stdout);
}

struct Options {
  std::string file;
  std::string pcap;
  std::string live;
  std::uint16_t port = 5555;
  std::optional<std::uint64_t> count;
  std::optional<double> timeout;
  std::string decode_dir;
  bool strict = false;
};

using ardrone_nav::tools::parseUnsigned;

std::optional<int> parseArgs(int argc, char** argv, Options& o) {
  auto fail = [](const std::string& msg) {
    std::fprintf(stderr, "pave_dump: %s (see --help)\n", msg.c_str());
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
    } else if (a == "--port") {
      const char* v = next();
      std::uint64_t n = 0;
      if (!v || !parseUnsigned(v, 65535, n) || n == 0) return fail("--port needs a port number 1..65535");
      o.port = static_cast<std::uint16_t>(n);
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
    } else if (a == "--decode") {
      const char* v = next();
      if (!v || !*v) return fail("--decode needs a directory");
      o.decode_dir = v;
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
  return std::nullopt;
}

// ----- one video stream: reassembly, JSON, decoding ----------------------------------------------------------

/// What the messages and the JSON say about where a stream comes from.
struct StreamOrigin {
  enum class Kind { kFile, kPcap, kLive } kind = Kind::kFile;
  std::string name;  // file name or drone address
  TcpFlowKey flow;   // kPcap, kLive
};

/// Shared by all streams of a run: output, counters, the decode directory.
struct Run {
  const Options& options;
  JsonWriter json;
  std::uint64_t frames = 0;
  std::uint64_t errors = 0;
  bool output_failed = false;  // a PNG could not be written: stop with status 1

  explicit Run(const Options& o) : options(o) {}
  bool done() const { return options.count && frames >= *options.count; }
  bool mustStop() const { return g_stop || output_failed || done() || (options.strict && errors > 0); }
};

class VideoStream {
 public:
  VideoStream(Run& run, StreamOrigin origin) : run_(run), origin_(std::move(origin)) {
    if (!run_.options.decode_dir.empty()) decoder_ = std::make_unique<H264Decoder>();
  }

  /// Feeds stream bytes that start at TCP stream offset `tcp_offset`, seen at `timestamp` (pcap record `record`).
  void feed(const std::uint8_t* data, std::size_t size, std::uint64_t tcp_offset, double timestamp,
            std::size_t record) {
    noteRecord(tcp_offset, record);
    timestamp_ = timestamp;
    record_ = record;
    reader_.feed(data, size);
    drain();
  }

  /// The capture lost `length` bytes at TCP stream offset `tcp_offset`: whatever frame was open is lost with them.
  void gap(std::uint64_t tcp_offset, std::uint64_t length, std::size_t record) {
    error(tcp_offset, record, "missing_bytes",
          std::to_string(length) + " bytes of the TCP stream are missing from the capture; resynchronising");
    reader_.finish();
    gaps_.emplace_back(reader_.streamOffset(), cumulativeGap() + length);
    drain();
  }

  /// End of the stream (FIN, RST, end of file): a frame still open is reported as cut short.
  void finish() {
    reader_.finish();
    drain();
  }

  bool decodeFailed() const { return decode_init_failed_; }

 private:
  std::uint64_t cumulativeGap() const { return gaps_.empty() ? 0 : gaps_.back().second; }

  // The TCP stream offset of a reader offset: the reader does not see the bytes a capture lost.
  std::uint64_t tcpOffset(std::uint64_t reader_offset) const {
    std::uint64_t add = 0;
    for (const auto& g : gaps_) {
      if (g.first <= reader_offset) add = g.second;
    }
    return reader_offset + add;
  }

  // Remembers which pcap record carried which stream bytes, for messages about offsets a little way back.
  void noteRecord(std::uint64_t tcp_offset, std::size_t record) {
    if (origin_.kind != StreamOrigin::Kind::kPcap) return;
    records_[tcp_offset] = record;
    // A message never points further back than one frame (the reader caps payloads at 4 MiB).
    while (records_.size() > 1 && records_.begin()->first + (16u << 20) < tcp_offset) records_.erase(records_.begin());
  }

  std::size_t recordAt(std::uint64_t tcp_offset) const {
    auto it = records_.upper_bound(tcp_offset);
    if (it == records_.begin()) return record_;
    return std::prev(it)->second;
  }

  std::string where(std::uint64_t tcp_offset, std::size_t record) const {
    switch (origin_.kind) {
      case StreamOrigin::Kind::kFile: return origin_.name + ": byte offset " + std::to_string(tcp_offset);
      case StreamOrigin::Kind::kPcap:
        return origin_.name + ": TCP " + origin_.flow.source.toString() + " -> " +
               origin_.flow.destination.toString() + ", stream byte " + std::to_string(tcp_offset) +
               " (pcap record " + std::to_string(record) + ")";
      case StreamOrigin::Kind::kLive:
        return "stream from " + origin_.flow.source.toString() + ", byte " + std::to_string(tcp_offset);
    }
    return origin_.name;
  }

  void error(std::uint64_t tcp_offset, std::size_t record, const char* code, const std::string& message) {
    ++run_.errors;
    std::fprintf(stderr, "pave_dump: error: %s: %s: %s\n", where(tcp_offset, record).c_str(), code, message.c_str());
  }

  void drain() {
    PaveReaderEvent e;
    while (reader_.nextEvent(e)) {
      const std::uint64_t at = tcpOffset(e.offset);
      std::string message = e.message;
      // The reader counts only the bytes it was fed; after a capture gap its own offsets run behind the stream's.
      if (at != e.offset) message += " (reader offsets leave out the " + std::to_string(at - e.offset) +
                                     " bytes missing from the capture)";
      error(at, recordAt(at), toString(e.code), message);
    }
    PaveFrame f;
    while (!run_.mustStop() && reader_.nextFrame(f)) frame(f);
  }

  void frame(const PaveFrame& f) {
    const std::uint64_t at = tcpOffset(f.stream_offset);
    ++run_.frames;
    JsonWriter& w = run_.json;
    w.clear();
    w.beginObject();
    w.member("index", run_.frames);
    w.key("source").beginObject();
    switch (origin_.kind) {
      case StreamOrigin::Kind::kFile: w.member("file", origin_.name); break;
      case StreamOrigin::Kind::kPcap:
        w.member("pcap", origin_.name).member("record", record_).member("timestamp", timestamp_);
        w.member("src", origin_.flow.source.toString()).member("dst", origin_.flow.destination.toString());
        break;
      case StreamOrigin::Kind::kLive:
        w.member("live", origin_.name).member("from", origin_.flow.source.toString());
        w.member("receive_time", timestamp_);
        break;
    }
    w.endObject();
    w.member("offset", at);
    writeHeader(w, f.header);
    const H264AccessUnitInfo nal = scanAccessUnit(f.payload.data(), f.payload.size());
    w.key("nal").beginObject();
    w.member("units", nal.nal_count).member("slices", nal.slice_count);
    w.member("idr_slice", nal.has_idr_slice).member("non_idr_slice", nal.has_non_idr_slice);
    w.member("sps", nal.has_sps).member("pps", nal.has_pps);
    w.member("sps_size", nal.sps_size).member("pps_size", nal.pps_size);
    w.endObject();
    if (decoder_) decode(w, f, at);
    w.endObject();
    std::fwrite(w.str().data(), 1, w.str().size(), stdout);
    std::fputc('\n', stdout);
    if (origin_.kind == StreamOrigin::Kind::kLive) std::fflush(stdout);
    if (std::ferror(stdout)) g_stop = true;  // the reader went away (| head)
  }

  static void writeHeader(JsonWriter& w, const PaveHeader& h) {
    w.key("header").beginObject();
    w.member("signature", std::string(h.signature.begin(), h.signature.end()));
    w.member("version", static_cast<unsigned>(h.version));
    w.member("video_codec", static_cast<unsigned>(h.video_codec));
    w.member("header_size", static_cast<unsigned>(h.header_size));
    w.member("payload_size", h.payload_size);
    w.member("encoded_width", static_cast<unsigned>(h.encoded_width));
    w.member("encoded_height", static_cast<unsigned>(h.encoded_height));
    w.member("display_width", static_cast<unsigned>(h.display_width));
    w.member("display_height", static_cast<unsigned>(h.display_height));
    w.member("frame_number", h.frame_number);
    w.member("timestamp_ms", h.timestamp_ms);
    w.member("total_chunks", static_cast<unsigned>(h.total_chunks));
    w.member("chunk_index", static_cast<unsigned>(h.chunk_index));
    w.member("frame_type", static_cast<unsigned>(h.frame_type));
    w.member("frame_type_name", toString(h.frame_type));
    w.member("control", static_cast<unsigned>(h.control));
    w.member("advertisement", h.isAdvertisement());
    w.member("last_frame", h.isLastFrame());
    w.member("stream_position", h.streamPosition());
    w.member("stream_position_low", h.stream_position_low);
    w.member("stream_position_high", h.stream_position_high);
    w.member("stream_id", static_cast<unsigned>(h.stream_id));
    w.member("total_slices", static_cast<unsigned>(h.total_slices));
    w.member("slice_index", static_cast<unsigned>(h.slice_index));
    w.member("header1_size", static_cast<unsigned>(h.header1_size));
    w.member("header2_size", static_cast<unsigned>(h.header2_size));
    w.member("advertised_size", h.advertised_size);
    w.endObject();
  }

  void decode(JsonWriter& w, const PaveFrame& f, std::uint64_t at) {
    w.key("decode").beginObject();
    if (!decoder_->ok()) {
      // Not the input's fault: say it once, as a failure of the tool.
      if (!decode_init_failed_) {
        std::fprintf(stderr, "pave_dump: the H.264 decoder cannot start: %s\n", decoder_->initError().message.c_str());
        decode_init_failed_ = true;
        run_.output_failed = true;
      }
      w.member("status", "unavailable").endObject();
      return;
    }
    auto r = decoder_->decode(f);
    if (!r.ok()) {
      error(at, record_, toString(r.error().code),
            "frame " + std::to_string(f.header.frame_number) + ": " + r.error().message);
      w.member("status", "error").member("error", toString(r.error().code)).member("message", r.error().message);
      w.endObject();
      return;
    }
    w.member("status", toString(r.value()));
    if (r.value() == H264DecodeStatus::kPicture && decoder_->bgr(image_)) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06u.png", static_cast<unsigned>(f.header.frame_number));
      const std::string path = (std::filesystem::path(run_.options.decode_dir) / name).string();
      bool written = false;
      try {
        written = cv::imwrite(path, image_);
      } catch (const cv::Exception& e) {  // OpenCV reports some failures by exception
        std::fprintf(stderr, "pave_dump: %s: %s\n", path.c_str(), e.what());
      }
      if (!written) {
        std::fprintf(stderr, "pave_dump: cannot write %s\n", path.c_str());
        run_.output_failed = true;
      }
      w.member("png", path).member("width", image_.cols).member("height", image_.rows);
    }
    w.endObject();
  }

  Run& run_;
  StreamOrigin origin_;
  PaveReader reader_;
  std::unique_ptr<H264Decoder> decoder_;
  cv::Mat image_;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> gaps_;  // reader offset at the gap, bytes lost so far
  std::map<std::uint64_t, std::size_t> records_;               // TCP stream offset -> pcap record
  double timestamp_ = 0.0;
  std::size_t record_ = 0;
  bool decode_init_failed_ = false;
};

int finalStatus(const Run& run) {
  std::fflush(stdout);
  if (run.output_failed) return kExitFailure;
  return run.errors > 0 ? kExitMalformed : kExitOk;
}

// ----- inputs ------------------------------------------------------------------------------------------------

int dumpFile(const Options& o, Run& run) {
  const bool from_stdin = o.file == "-";
  std::FILE* f = from_stdin ? stdin : std::fopen(o.file.c_str(), "rb");
  if (f == nullptr) {
    std::fprintf(stderr, "pave_dump: cannot open %s: %s\n", o.file.c_str(), std::strerror(errno));
    return kExitFailure;
  }
  StreamOrigin origin;
  origin.kind = StreamOrigin::Kind::kFile;
  origin.name = from_stdin ? "(stdin)" : o.file;
  VideoStream stream(run, origin);
  std::vector<std::uint8_t> buf(1 << 16);
  std::uint64_t offset = 0;
  bool read_error = false;
  while (!run.mustStop()) {
    const std::size_t n = std::fread(buf.data(), 1, buf.size(), f);
    if (n == 0) {
      read_error = std::ferror(f) != 0;
      break;
    }
    stream.feed(buf.data(), n, offset, 0.0, 0);
    offset += n;
  }
  if (!from_stdin) std::fclose(f);
  if (read_error) {
    std::fprintf(stderr, "pave_dump: cannot read %s\n", origin.name.c_str());
    return kExitFailure;
  }
  if (!run.mustStop()) stream.finish();
  if (offset == 0) {
    ++run.errors;
    std::fprintf(stderr, "pave_dump: error: %s: the stream is empty\n", origin.name.c_str());
  }
  return finalStatus(run);
}

int dumpPcap(const Options& o, Run& run) {
  auto reader = CaptureReader::open(o.pcap);
  if (!reader.ok()) {
    std::fprintf(stderr, "pave_dump: %s\n", reader.error().message.c_str());
    return kExitFailure;
  }
  CaptureReader& capture = reader.value();
  TcpReassembler tcp;
  std::vector<TcpStreamEvent> events;
  std::map<TcpFlowKey, std::unique_ptr<VideoStream>> streams;
  std::uint64_t segments = 0;

  auto handle = [&](const TcpStreamEvent& e) {
    auto it = streams.find(e.flow);
    if (e.type == TcpEventType::kOpen) {
      if (it != streams.end()) it->second->finish();  // a new connection on the same 4-tuple
      StreamOrigin origin;
      origin.kind = StreamOrigin::Kind::kPcap;
      origin.name = o.pcap;
      origin.flow = e.flow;
      streams[e.flow] = std::make_unique<VideoStream>(run, origin);
      return;
    }
    if (it == streams.end()) return;
    switch (e.type) {
      case TcpEventType::kData:
        it->second->feed(e.data.data(), e.data.size(), e.stream_offset, e.timestamp, e.record);
        break;
      case TcpEventType::kGap: it->second->gap(e.stream_offset, e.gap_length, e.record); break;
      case TcpEventType::kClose:
      case TcpEventType::kReset:
        it->second->finish();
        streams.erase(it);
        break;
      case TcpEventType::kOpen: break;
    }
  };

  while (!run.mustStop()) {
    auto next = capture.next();
    if (!next.ok()) {
      ++run.errors;
      std::fprintf(stderr, "pave_dump: error: %s: %s\n", o.pcap.c_str(), next.error().message.c_str());
      if (next.error().fatal) break;
      continue;
    }
    if (!next.value()) break;
    const Ipv4Datagram& d = *next.value();
    if (d.protocol != kIpProtocolTcp) continue;
    auto segment = parseTcp(d.source, d.destination, d.payload.data(), d.payload.size());
    if (!segment.ok()) {
      ++run.errors;
      std::fprintf(stderr, "pave_dump: error: %s: pcap record %zu, TCP header byte %zu of the segment from %s: %s\n",
                   o.pcap.c_str(), d.record, segment.error().offset, ipv4ToString(d.source).c_str(),
                   segment.error().message.c_str());
      continue;
    }
    if (segment.value().source.port != o.port) continue;
    ++segments;
    events.clear();
    tcp.push(segment.value(), d.timestamp, events, d.record);
    for (const auto& e : events) {
      if (run.mustStop()) break;
      handle(e);
    }
  }
  if (!run.mustStop()) {
    events.clear();
    tcp.flush(events);
    for (const auto& e : events) handle(e);
    for (auto& s : streams) s.second->finish();
  }
  if (segments == 0 && run.errors == 0) {
    std::fprintf(stderr, "pave_dump: warning: %s: no TCP segment from source port %u in %zu records\n", o.pcap.c_str(),
                 static_cast<unsigned>(o.port), capture.stats().records);
  }
  return finalStatus(run);
}

int dumpLive(const Options& o, Run& run) {
  auto address = Endpoint::parseAddress(o.live);
  if (!address.ok()) {
    std::fprintf(stderr, "pave_dump: --live: %s\n", address.error().message.c_str());
    return kExitFailure;
  }
  const Endpoint drone(address.value(), o.port);
  const auto start = Clock::now();
  const auto deadline = o.timeout ? start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(*o.timeout))
                                  : Clock::time_point::max();
  const Timeout connect_timeout = std::min<Clock::duration>(std::chrono::seconds(5), deadline - start);
  auto connected = TcpStream::connect(drone, connect_timeout);
  if (!connected.ok()) {
    std::fprintf(stderr, "pave_dump: %s\n", connected.error().message.c_str());
    return kExitFailure;
  }
  TcpStream& socket = connected.value();
  StreamOrigin origin;
  origin.kind = StreamOrigin::Kind::kLive;
  origin.name = o.live;
  origin.flow = TcpFlowKey{drone, socket.localEndpoint().ok() ? socket.localEndpoint().value() : Endpoint()};
  VideoStream stream(run, origin);
  std::vector<std::uint8_t> buf(1 << 16);
  std::uint64_t offset = 0;
  bool closed = false;
  while (!run.mustStop()) {
    const auto now = Clock::now();
    if (now >= deadline) break;
    auto r = socket.read(buf.data(), buf.size(), std::min<Clock::duration>(std::chrono::milliseconds(100), deadline - now));
    if (!r.ok()) {
      if (r.error().code == NetErrorCode::kTimeout) continue;
      if (r.error().code == NetErrorCode::kClosed) {
        closed = true;
        break;
      }
      std::fprintf(stderr, "pave_dump: %s\n", r.error().message.c_str());
      return kExitFailure;
    }
    const double t = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    stream.feed(buf.data(), r.value(), offset, t, 0);
    offset += r.value();
  }
  // Stopping by ourselves (count, timeout, signal) leaves the last frame open on purpose: only a stream the drone
  // ended is checked for a frame cut short.
  if (closed) stream.finish();
  const int status = finalStatus(run);
  if (status == kExitOk && o.count && run.frames < *o.count && !g_stop) {
    std::fprintf(stderr, "pave_dump: %s after %llu of %llu frames from %s\n", closed ? "the stream ended" : "timed out",
                 static_cast<unsigned long long>(run.frames), static_cast<unsigned long long>(*o.count),
                 drone.toString().c_str());
    return kExitFailure;
  }
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  if (auto code = parseArgs(argc, argv, options)) return *code;
  if (!options.decode_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options.decode_dir, ec);
    if (ec) {
      std::fprintf(stderr, "pave_dump: cannot create %s: %s\n", options.decode_dir.c_str(), ec.message().c_str());
      return kExitFailure;
    }
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::signal(SIGPIPE, SIG_IGN);
  Run run(options);
  if (!options.pcap.empty()) return dumpPcap(options, run);
  if (!options.live.empty()) return dumpLive(options, run);
  return dumpFile(options, run);
}
