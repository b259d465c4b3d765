#include "ardrone_nav/core/protocol/at_commands.h"

#include <charconv>
#include <cstring>
#include <limits>
#include <optional>

namespace ardrone_nav {
namespace core {

std::int32_t atFloatToInt(float f) {
  std::int32_t i;
  static_assert(sizeof i == sizeof f, "float and int32 must have the same size");
  std::memcpy(&i, &f, sizeof i);
  return i;
}

float atIntToFloat(std::int32_t i) {
  float f;
  std::memcpy(&f, &i, sizeof f);
  return f;
}

// ---------------------------------------------------------------------------------------------------------------
// Encoder

void AtEncoder::begin(const char* name) {
  scratch_.clear();
  scratch_ += "AT*";
  scratch_ += name;
  scratch_ += '=';
  char buf[16];
  auto r = std::to_chars(buf, buf + sizeof buf, seq_);
  scratch_.append(buf, r.ptr);
}

void AtEncoder::argInt(std::int64_t v) {
  char buf[24];
  buf[0] = ',';
  auto r = std::to_chars(buf + 1, buf + sizeof buf, v);
  scratch_.append(buf, r.ptr);
}

bool AtEncoder::argString(std::string_view s) {
  for (unsigned char c : s) {
    // The protocol has no escapes: a quote or a line end would end the argument or the command early.
    if (c == '"' || c < 0x20 || c == 0x7f) return false;
  }
  scratch_ += ",\"";
  scratch_.append(s.data(), s.size());
  scratch_ += '"';
  return true;
}

AtEncodeStatus AtEncoder::commit() {
  scratch_ += '\r';
  if (scratch_.size() > kAtMaxDatagram) return AtEncodeStatus::TooLong;
  // The open datagram is the last one: it starts where the one before it ends.
  const std::size_t start = ends_.size() < 2 ? 0 : ends_[ends_.size() - 2];
  if (ends_.empty() || buf_.size() - start + scratch_.size() > kAtMaxDatagram) {
    ends_.push_back(buf_.size());  // open a new, empty datagram
  }
  buf_ += scratch_;
  ends_.back() = buf_.size();
  ++seq_;  // only a command that is really sent consumes a sequence number
  return AtEncodeStatus::Ok;
}

void AtEncoder::ref(std::uint32_t bits) {
  begin("REF");
  argInt(bits);
  commit();
}

void AtEncoder::pcmd(std::int32_t flag, float roll, float pitch, float gaz, float yaw) {
  begin("PCMD");
  argInt(flag);
  argFloat(roll);
  argFloat(pitch);
  argFloat(gaz);
  argFloat(yaw);
  commit();
}

void AtEncoder::pcmdMag(std::int32_t flag, float roll, float pitch, float gaz, float yaw, float psi,
                        float psi_accuracy) {
  begin("PCMD_MAG");
  argInt(flag);
  argFloat(roll);
  argFloat(pitch);
  argFloat(gaz);
  argFloat(yaw);
  argFloat(psi);
  argFloat(psi_accuracy);
  commit();
}

void AtEncoder::ftrim() {
  begin("FTRIM");
  commit();
}

AtEncodeStatus AtEncoder::config(std::string_view key, std::string_view value) {
  begin("CONFIG");
  if (!argString(key) || !argString(value)) return AtEncodeStatus::BadString;
  return commit();
}

AtEncodeStatus AtEncoder::configIds(std::string_view session, std::string_view profile,
                                    std::string_view application) {
  begin("CONFIG_IDS");
  if (!argString(session) || !argString(profile) || !argString(application)) return AtEncodeStatus::BadString;
  return commit();
}

void AtEncoder::comwdg() {
  begin("COMWDG");
  commit();
}

void AtEncoder::ctrl(int mode, int argument) {
  begin("CTRL");
  argInt(mode);
  argInt(argument);
  commit();
}

void AtEncoder::calib(int device) {
  begin("CALIB");
  argInt(device);
  commit();
}

std::string_view AtEncoder::datagram(std::size_t i) const {
  const std::size_t start = i == 0 ? 0 : ends_[i - 1];
  return std::string_view(buf_.data() + start, ends_[i] - start);
}

std::vector<std::string> AtEncoder::datagrams() const {
  std::vector<std::string> out;
  out.reserve(ends_.size());
  for (std::size_t i = 0; i < ends_.size(); ++i) out.emplace_back(datagram(i));
  return out;
}

void AtEncoder::clear() {
  buf_.clear();
  ends_.clear();
}

// ---------------------------------------------------------------------------------------------------------------
// Parser

const char* atCommandName(AtCommandType type) {
  switch (type) {
    case AtCommandType::Ref: return "REF";
    case AtCommandType::Pcmd: return "PCMD";
    case AtCommandType::PcmdMag: return "PCMD_MAG";
    case AtCommandType::Ftrim: return "FTRIM";
    case AtCommandType::Config: return "CONFIG";
    case AtCommandType::ConfigIds: return "CONFIG_IDS";
    case AtCommandType::Comwdg: return "COMWDG";
    case AtCommandType::Ctrl: return "CTRL";
    case AtCommandType::Calib: return "CALIB";
  }
  return "?";
}

namespace {

struct CommandSpec {
  const char* name;
  AtCommandType type;
};

constexpr CommandSpec kSpecs[] = {
    {"REF", AtCommandType::Ref},         {"PCMD", AtCommandType::Pcmd},
    {"PCMD_MAG", AtCommandType::PcmdMag}, {"FTRIM", AtCommandType::Ftrim},
    {"CONFIG", AtCommandType::Config},   {"CONFIG_IDS", AtCommandType::ConfigIds},
    {"COMWDG", AtCommandType::Comwdg},   {"CTRL", AtCommandType::Ctrl},
    {"CALIB", AtCommandType::Calib},
};

AtParseError makeError(AtParseErrc code, std::size_t offset, std::string message) {
  AtParseError e;
  e.code = code;
  e.offset = offset;
  e.message = std::move(message);
  return e;
}

// Walks the comma-separated arguments after "AT*NAME=".
class ArgCursor {
 public:
  ArgCursor(std::string_view text, std::size_t pos) : text_(text), pos_(pos) {}

  bool atEnd() const { return pos_ >= text_.size(); }
  std::size_t pos() const { return pos_; }

  // The next token up to ',' or the end; a leading ',' is consumed first except for the first token.
  bool nextToken(std::string_view& token, bool first) {
    if (!first) {
      if (atEnd() || text_[pos_] != ',') return false;
      ++pos_;
    } else if (atEnd()) {
      return false;
    }
    std::size_t end = pos_;
    if (end < text_.size() && text_[end] == '"') {
      // A quoted string runs to the next quote: commas inside are part of the value.
      const std::size_t close = text_.find('"', end + 1);
      end = close == std::string_view::npos ? text_.size() : close + 1;
    } else {
      while (end < text_.size() && text_[end] != ',') ++end;
    }
    token = text_.substr(pos_, end - pos_);
    pos_ = end;
    return true;
  }

 private:
  std::string_view text_;
  std::size_t pos_;
};

template <typename T>
bool parseDecimal(std::string_view token, T& out) {
  if (token.empty()) return false;
  const char* first = token.data();
  const char* last = token.data() + token.size();
  if (*first == '+') ++first;  // from_chars rejects '+', some clients write it
  auto r = std::from_chars(first, last, out);
  return r.ec == std::errc() && r.ptr == last;
}

bool parseQuoted(std::string_view token, std::string& out) {
  if (token.size() < 2 || token.front() != '"' || token.back() != '"') return false;
  out.assign(token.data() + 1, token.size() - 2);
  return true;
}

}  // namespace

Result<AtCommand, AtParseError> parseAtCommand(std::string_view text) {
  if (text.size() > kAtMaxDatagram) {
    return makeError(AtParseErrc::TooLong, kAtMaxDatagram, "command longer than 1024 bytes");
  }
  if (text.size() < 3 || text.compare(0, 3, "AT*") != 0) {
    return makeError(AtParseErrc::NotAnAtCommand, 0, "command does not start with AT*");
  }
  const std::size_t eq = text.find('=');
  if (eq == std::string_view::npos) {
    return makeError(AtParseErrc::MissingEquals, text.size(), "no '=' after the command name");
  }
  const std::string_view name = text.substr(3, eq - 3);
  const CommandSpec* spec = nullptr;
  for (const auto& s : kSpecs) {
    if (name == s.name) spec = &s;
  }
  if (spec == nullptr) {
    return makeError(AtParseErrc::UnknownCommand, 3, "unknown command AT*" + std::string(name));
  }

  AtCommand cmd;
  cmd.type = spec->type;
  ArgCursor args(text, eq + 1);
  std::string_view token;
  if (!args.nextToken(token, true) || !parseDecimal(token, cmd.seq)) {
    return makeError(AtParseErrc::BadSequence, eq + 1,
                     std::string("AT*") + spec->name + ": sequence number is not a decimal uint32");
  }

  // Reads the next argument as an int32 (or float bits), or a quoted string.
  auto intArg = [&](std::int32_t& out, const char* what) -> std::optional<AtParseError> {
    const std::size_t at = args.pos();
    if (!args.nextToken(token, false)) {
      return makeError(AtParseErrc::MissingArgument, at,
                       std::string("AT*") + spec->name + ": missing argument " + what);
    }
    if (!parseDecimal(token, out)) {
      return makeError(AtParseErrc::BadInteger, at + 1,
                       std::string("AT*") + spec->name + ": argument " + what + " is not a decimal int32");
    }
    return std::nullopt;
  };
  auto floatArg = [&](float& out, const char* what) -> std::optional<AtParseError> {
    std::int32_t bits = 0;
    if (auto e = intArg(bits, what)) return e;
    out = atIntToFloat(bits);
    return std::nullopt;
  };
  auto stringArg = [&](std::string& out, const char* what) -> std::optional<AtParseError> {
    const std::size_t at = args.pos();
    if (!args.nextToken(token, false)) {
      return makeError(AtParseErrc::MissingArgument, at,
                       std::string("AT*") + spec->name + ": missing argument " + what);
    }
    if (!parseQuoted(token, out)) {
      return makeError(AtParseErrc::BadString, at + 1,
                       std::string("AT*") + spec->name + ": argument " + what + " is not a quoted string");
    }
    return std::nullopt;
  };

  std::optional<AtParseError> err;
  switch (cmd.type) {
    case AtCommandType::Ref: {
      // REF bits are an unsigned field; clients print them as int32 or uint32, so accept both ranges.
      const std::size_t at = args.pos();
      std::int64_t bits = 0;
      if (!args.nextToken(token, false)) {
        err = makeError(AtParseErrc::MissingArgument, at, "AT*REF: missing argument bits");
      } else if (!parseDecimal(token, bits) || bits < std::numeric_limits<std::int32_t>::min() ||
                 bits > std::numeric_limits<std::uint32_t>::max()) {
        err = makeError(AtParseErrc::BadInteger, at + 1, "AT*REF: argument bits is not a decimal 32-bit integer");
      } else {
        cmd.ref_bits = static_cast<std::uint32_t>(bits);
      }
      break;
    }
    case AtCommandType::Pcmd:
    case AtCommandType::PcmdMag:
      if (!(err = intArg(cmd.pcmd.flag, "flag")) && !(err = floatArg(cmd.pcmd.roll, "roll")) &&
          !(err = floatArg(cmd.pcmd.pitch, "pitch")) && !(err = floatArg(cmd.pcmd.gaz, "gaz")) &&
          !(err = floatArg(cmd.pcmd.yaw, "yaw")) && cmd.type == AtCommandType::PcmdMag) {
        if (!(err = floatArg(cmd.pcmd.psi, "psi"))) err = floatArg(cmd.pcmd.psi_accuracy, "psi_accuracy");
      }
      break;
    case AtCommandType::Config:
      if (!(err = stringArg(cmd.key, "key"))) err = stringArg(cmd.value, "value");
      break;
    case AtCommandType::ConfigIds:
      if (!(err = stringArg(cmd.session, "session")) && !(err = stringArg(cmd.profile, "profile"))) {
        err = stringArg(cmd.application, "application");
      }
      break;
    case AtCommandType::Ctrl: {
      std::int32_t mode = 0, argument = 0;
      if (!(err = intArg(mode, "mode"))) {
        // Some clients send AT*CTRL=seq,mode without the second argument.
        if (!args.atEnd()) err = intArg(argument, "argument");
      }
      cmd.ctrl_mode = mode;
      cmd.ctrl_argument = argument;
      break;
    }
    case AtCommandType::Calib: {
      std::int32_t device = 0;
      err = intArg(device, "device");
      cmd.calib_device = device;
      break;
    }
    case AtCommandType::Ftrim:
    case AtCommandType::Comwdg:
      break;
  }
  if (err) return *err;
  if (!args.atEnd()) {
    return makeError(AtParseErrc::ExtraArgument, args.pos(),
                     std::string("AT*") + spec->name + ": unexpected text after the last argument");
  }
  return cmd;
}

std::size_t parseAtDatagram(const char* data, std::size_t size, std::vector<AtCommand>& commands,
                            std::vector<AtParseError>& errors) {
  if (size > kAtMaxDatagram) {
    errors.push_back(makeError(AtParseErrc::TooLong, kAtMaxDatagram, "datagram longer than 1024 bytes"));
    return 0;
  }
  std::size_t parsed = 0;
  std::size_t start = 0;
  while (start < size) {
    std::size_t end = start;
    while (end < size && data[end] != '\r' && data[end] != '\n') ++end;
    if (end > start) {
      auto r = parseAtCommand(std::string_view(data + start, end - start));
      if (r) {
        commands.push_back(std::move(r).value());
        ++parsed;
      } else {
        AtParseError e = r.error();
        e.offset += start;
        errors.push_back(std::move(e));
      }
    }
    start = end + 1;
  }
  return parsed;
}

}  // namespace core
}  // namespace ardrone_nav
