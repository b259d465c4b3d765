#include <gtest/gtest.h>

#include <string>

#include "ardrone_nav/core/protocol/at_commands.h"

using namespace ardrone_nav::core;

TEST(AtFloat, MatchesTheProtocolTable) {
  // docs/wire-protocol.md, AT commands: a float travels as the decimal value of the int32 with the same bits
  EXPECT_EQ(atFloatToInt(-0.8f), -1085485875);
  EXPECT_EQ(atFloatToInt(0.5f), 1056964608);
  EXPECT_EQ(atFloatToInt(-0.5f), -1090519040);
  EXPECT_EQ(atFloatToInt(0.25f), 1048576000);
  EXPECT_EQ(atFloatToInt(0.1f), 1036831949);
  EXPECT_EQ(atFloatToInt(1.0f), 1065353216);
  EXPECT_EQ(atFloatToInt(-1.0f), -1082130432);
  EXPECT_EQ(atFloatToInt(0.0f), 0);
  for (float f : {-0.8f, 0.5f, 0.1f, -1.0f, 3.25e-7f}) EXPECT_EQ(atIntToFloat(atFloatToInt(f)), f);
}

TEST(AtEncoder, RefVectors) {
  AtEncoder enc;
  enc.takeoff();
  enc.land();
  enc.emergency();
  enc.ref(0);
  ASSERT_EQ(enc.datagramCount(), 1u);
  EXPECT_EQ(enc.datagram(0), "AT*REF=1,290718208\rAT*REF=2,290717696\rAT*REF=3,290717952\rAT*REF=4,0\r");
  EXPECT_EQ(enc.nextSeq(), 5u);
}

TEST(AtEncoder, EveryCommandByteExact) {
  AtEncoder enc(7);
  enc.pcmd(kPcmdProgressive, -0.8f, 0.5f, -0.5f, 0.25f);
  enc.hover();
  enc.pcmdMag(kPcmdProgressive | kPcmdCombinedYaw, 0.1f, 1.0f, -1.0f, 0.f, 0.5f, 0.25f);
  enc.ftrim();
  EXPECT_EQ(enc.config("general:navdata_demo", "FALSE"), AtEncodeStatus::Ok);
  EXPECT_EQ(enc.configIds("ad1efdac", "992f7f4f", "510acf97"), AtEncodeStatus::Ok);
  enc.comwdg();
  enc.ctrl(kCtrlAck);
  enc.calib(0);
  ASSERT_EQ(enc.datagramCount(), 1u);
  EXPECT_EQ(std::string(enc.datagram(0)),
            "AT*PCMD=7,1,-1085485875,1056964608,-1090519040,1048576000\r"
            "AT*PCMD=8,0,0,0,0,0\r"
            "AT*PCMD_MAG=9,3,1036831949,1065353216,-1082130432,0,1056964608,1048576000\r"
            "AT*FTRIM=10\r"
            "AT*CONFIG=11,\"general:navdata_demo\",\"FALSE\"\r"
            "AT*CONFIG_IDS=12,\"ad1efdac\",\"992f7f4f\",\"510acf97\"\r"
            "AT*COMWDG=13\r"
            "AT*CTRL=14,5,0\r"
            "AT*CALIB=15,0\r");
}

TEST(AtEncoder, RejectsStringsThatCannotBeQuotedAndKeepsTheSequence) {
  AtEncoder enc;
  EXPECT_EQ(enc.config("video:bitrate", "1\"000"), AtEncodeStatus::BadString);
  EXPECT_EQ(enc.config("a\rb", "1"), AtEncodeStatus::BadString);
  EXPECT_EQ(enc.config("custom:x", std::string(1100, 'x')), AtEncodeStatus::TooLong);
  EXPECT_EQ(enc.datagramCount(), 0u);
  EXPECT_EQ(enc.nextSeq(), 1u);  // a refused command consumes no sequence number
  enc.comwdg();
  EXPECT_EQ(enc.datagram(0), "AT*COMWDG=1\r");
}

TEST(AtEncoder, PacksIntoDatagramsOfAtMost1024BytesWithoutSplitting) {
  AtEncoder enc;
  std::string all;
  for (int i = 0; i < 300; ++i) {
    ASSERT_EQ(enc.config("control:altitude_max", std::to_string(1000 + i)), AtEncodeStatus::Ok);
    enc.pcmd(1, 0.1f * (i % 10), -0.2f, 0.3f, -0.4f);
  }
  ASSERT_GT(enc.datagramCount(), 10u);
  std::uint32_t expected_seq = 1;
  for (std::size_t d = 0; d < enc.datagramCount(); ++d) {
    const std::string dg(enc.datagram(d));
    EXPECT_LE(dg.size(), kAtMaxDatagram);
    ASSERT_FALSE(dg.empty());
    EXPECT_EQ(dg.back(), '\r') << "datagram " << d << " ends inside a command";
    EXPECT_EQ(dg.compare(0, 3, "AT*"), 0) << "datagram " << d << " starts inside a command";
    // Every command parses back, in sequence.
    std::vector<AtCommand> cmds;
    std::vector<AtParseError> errors;
    parseAtDatagram(dg.data(), dg.size(), cmds, errors);
    EXPECT_TRUE(errors.empty());
    for (const auto& c : cmds) EXPECT_EQ(c.seq, expected_seq++);
    // A datagram is only closed when the next command would not fit.
    if (d + 1 < enc.datagramCount()) {
      const std::string next(enc.datagram(d + 1));
      EXPECT_GT(dg.size() + next.find('\r') + 1, kAtMaxDatagram);
    }
    all += dg;
  }
  EXPECT_EQ(expected_seq, 601u);
  enc.clear();
  EXPECT_EQ(enc.datagramCount(), 0u);
  enc.comwdg();
  EXPECT_EQ(enc.datagram(0), "AT*COMWDG=601\r");
}

TEST(AtParser, RoundTripsEveryCommand) {
  AtEncoder enc(1);
  enc.takeoff();
  enc.pcmd(kPcmdProgressive, -0.8f, 0.5f, -0.5f, 0.25f);
  enc.pcmdMag(kPcmdProgressive, 0.1f, 0.2f, 0.3f, 0.4f, -0.5f, 0.6f);
  enc.ftrim();
  enc.config("video:video_channel", "1");
  enc.configIds("ad1efdac", "992f7f4f", "510acf97");
  enc.comwdg();
  enc.ctrl(kCtrlGetConfig, 0);
  enc.calib(0);
  std::vector<AtCommand> cmds;
  std::vector<AtParseError> errors;
  const auto dg = enc.datagram(0);
  EXPECT_EQ(parseAtDatagram(dg.data(), dg.size(), cmds, errors), 9u);
  ASSERT_TRUE(errors.empty()) << errors[0].message;
  ASSERT_EQ(cmds.size(), 9u);
  EXPECT_EQ(cmds[0].type, AtCommandType::Ref);
  EXPECT_TRUE(cmds[0].takeoff());
  EXPECT_FALSE(cmds[0].emergency());
  EXPECT_EQ(cmds[1].type, AtCommandType::Pcmd);
  EXPECT_EQ(cmds[1].pcmd.flag, 1);
  EXPECT_EQ(cmds[1].pcmd.roll, -0.8f);
  EXPECT_EQ(cmds[1].pcmd.pitch, 0.5f);
  EXPECT_EQ(cmds[1].pcmd.gaz, -0.5f);
  EXPECT_EQ(cmds[1].pcmd.yaw, 0.25f);
  EXPECT_EQ(cmds[2].type, AtCommandType::PcmdMag);
  EXPECT_EQ(cmds[2].pcmd.psi, -0.5f);
  EXPECT_EQ(cmds[2].pcmd.psi_accuracy, 0.6f);
  EXPECT_EQ(cmds[3].type, AtCommandType::Ftrim);
  EXPECT_EQ(cmds[4].key, "video:video_channel");
  EXPECT_EQ(cmds[4].value, "1");
  EXPECT_EQ(cmds[5].application, "510acf97");
  EXPECT_EQ(cmds[6].type, AtCommandType::Comwdg);
  EXPECT_EQ(cmds[7].ctrl_mode, kCtrlGetConfig);
  EXPECT_EQ(cmds[8].calib_device, 0);
  for (std::size_t i = 0; i < cmds.size(); ++i) EXPECT_EQ(cmds[i].seq, i + 1);
}

TEST(AtParser, AcceptsWhatRealClientsSend) {
  // '\n' terminators, '\r\n', no terminator on the last one, seq 0, REF without the constant bits,
  // CTRL without its second argument, commas inside a quoted value.
  const std::string dg =
      "AT*REF=0,512\nAT*REF=1,256\r\nAT*PCMD=2,0,0,0,0,0\r\rAT*CTRL=3,5\rAT*CONFIG=4,\"custom:x\",\"a,b\"\r"
      "AT*COMWDG=5";
  std::vector<AtCommand> cmds;
  std::vector<AtParseError> errors;
  EXPECT_EQ(parseAtDatagram(dg.data(), dg.size(), cmds, errors), 6u);
  EXPECT_TRUE(errors.empty());
  ASSERT_EQ(cmds.size(), 6u);
  EXPECT_EQ(cmds[0].seq, 0u);
  EXPECT_TRUE(cmds[0].takeoff());
  EXPECT_TRUE(cmds[1].emergency());
  EXPECT_FALSE(cmds[1].takeoff());
  EXPECT_EQ(cmds[3].ctrl_mode, 5);
  EXPECT_EQ(cmds[3].ctrl_argument, 0);
  EXPECT_EQ(cmds[4].value, "a,b");
  EXPECT_EQ(cmds[5].type, AtCommandType::Comwdg);
}

TEST(AtParser, RejectsMalformedCommandsWithTypedErrors) {
  struct Case {
    const char* text;
    AtParseErrc code;
  };
  const Case cases[] = {
      {"XT*REF=1,0", AtParseErrc::NotAnAtCommand},
      {"AT*LED=1,0,0,0", AtParseErrc::UnknownCommand},
      {"AT*REF", AtParseErrc::MissingEquals},
      {"AT*REF=,0", AtParseErrc::BadSequence},
      {"AT*REF=-1,0", AtParseErrc::BadSequence},
      {"AT*REF=x1,0", AtParseErrc::BadSequence},
      {"AT*REF=1", AtParseErrc::MissingArgument},
      {"AT*REF=1,0x200", AtParseErrc::BadInteger},
      {"AT*REF=1,99999999999", AtParseErrc::BadInteger},
      {"AT*PCMD=1,1,0,0,0", AtParseErrc::MissingArgument},
      {"AT*PCMD=1,1,0,0,0,0.5", AtParseErrc::BadInteger},
      {"AT*PCMD=1,1,0,0,0,2147483648", AtParseErrc::BadInteger},
      {"AT*PCMD=1,1,0,0,0,0,0", AtParseErrc::ExtraArgument},
      {"AT*CONFIG=1,general:navdata_demo,\"TRUE\"", AtParseErrc::BadString},
      {"AT*CONFIG=1,\"general:navdata_demo\",\"TRUE", AtParseErrc::BadString},
      {"AT*CONFIG=1,\"general:navdata_demo\"", AtParseErrc::MissingArgument},
      {"AT*FTRIM=1,1", AtParseErrc::ExtraArgument},
      {"AT*CALIB=1", AtParseErrc::MissingArgument},
  };
  for (const auto& c : cases) {
    auto r = parseAtCommand(c.text);
    ASSERT_FALSE(r.ok()) << c.text;
    EXPECT_EQ(r.error().code, c.code) << c.text << ": " << r.error().message;
    EXPECT_FALSE(r.error().message.empty());
  }
}

TEST(AtParser, BadCommandsDoNotStopTheOthersAndCarryTheirOffset) {
  const std::string dg = "AT*COMWDG=1\rAT*PCMD=2,1\rAT*COMWDG=3\r";
  std::vector<AtCommand> cmds;
  std::vector<AtParseError> errors;
  EXPECT_EQ(parseAtDatagram(dg.data(), dg.size(), cmds, errors), 2u);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].code, AtParseErrc::MissingArgument);
  EXPECT_GE(errors[0].offset, 12u);  // inside the second command
  EXPECT_LE(errors[0].offset, 24u);
  const std::string big(1025, 'A');
  cmds.clear();
  errors.clear();
  EXPECT_EQ(parseAtDatagram(big.data(), big.size(), cmds, errors), 0u);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].code, AtParseErrc::TooLong);
}

TEST(AtSequenceFilter, FollowsTheDroneRule) {
  AtSequenceFilter f;
  EXPECT_TRUE(f.accept(0));   // clients that start at 0
  EXPECT_TRUE(f.accept(1));
  EXPECT_TRUE(f.accept(5));
  EXPECT_TRUE(f.accept(5));   // equal is not below the last valid one
  EXPECT_FALSE(f.accept(4));  // below: ignored
  EXPECT_TRUE(f.accept(1));   // seq 1 resets
  EXPECT_TRUE(f.accept(2));
  EXPECT_FALSE(f.accept(0));
}

TEST(AtParser, SurvivesArbitraryBytes) {
  std::uint32_t state = 12345;
  auto next = [&] { return state = state * 1664525u + 1013904223u; };
  const std::string alphabet = "AT*REFPCMD_MAGCONFIGS=,\"\r\n-0123456789";
  std::vector<AtCommand> cmds;
  std::vector<AtParseError> errors;
  for (int i = 0; i < 20000; ++i) {
    std::string s(next() % 200, '\0');
    for (auto& ch : s) ch = (next() & 1) ? alphabet[next() % alphabet.size()] : static_cast<char>(next());
    cmds.clear();
    errors.clear();
    parseAtDatagram(s.data(), s.size(), cmds, errors);
    for (const auto& e : errors) EXPECT_LE(e.offset, s.size());
  }
}
