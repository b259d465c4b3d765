#include <gtest/gtest.h>

#include <cmath>

#include "ardrone_nav/core/sim/link_model.h"

using namespace ardrone_nav::core::sim;

TEST(LinkModel, DelaysWithJitterKeepOrderAndMatchTheirParameters) {
  LinkParams p;
  p.navdata_delay = 0.1;
  p.navdata_jitter = 0.01;
  LinkModel link(p, 7);
  double last = 0.0, sum = 0.0, sum2 = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double t = i * 0.005;
    auto a = link.deliver(LinkChannel::Navdata, t);
    ASSERT_TRUE(a.has_value());
    EXPECT_GE(*a, last);
    last = *a;
    sum += *a - t;
    sum2 += (*a - t) * (*a - t);
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.1, 0.002);
  EXPECT_NEAR(sd, 0.01, 0.003);  // order keeping trims the spread a little
}

TEST(LinkModel, LossRateAndOutages) {
  LinkParams p;
  p.command_loss = 0.2;
  p.outages = {{10.0, 3.0, static_cast<unsigned>(LinkChannel::Navdata)}};
  LinkModel link(p, 3);
  int lost = 0;
  for (int i = 0; i < 10000; ++i) lost += !link.deliver(LinkChannel::Commands, i * 0.01).has_value();
  EXPECT_NEAR(lost / 10000.0, 0.2, 0.02);
  EXPECT_TRUE(link.deliver(LinkChannel::Navdata, 9.99).has_value());
  EXPECT_FALSE(link.deliver(LinkChannel::Navdata, 10.0).has_value());
  EXPECT_FALSE(link.deliver(LinkChannel::Navdata, 12.99).has_value());
  EXPECT_TRUE(link.deliver(LinkChannel::Navdata, 13.0).has_value());
  EXPECT_TRUE(link.deliver(LinkChannel::Video, 11.0).has_value());  // other channels unaffected
  EXPECT_EQ(link.counters(LinkChannel::Navdata).outage_dropped, 2u);
}

TEST(LinkModel, VideoStallHoldsFramesThenDeliversThemInABurst) {
  LinkParams p;
  p.video_delay = 0.05;
  p.video_jitter = 0.0;
  p.video_stalls = {{5.0, 1.0}};
  LinkModel link(p, 1);
  EXPECT_DOUBLE_EQ(*link.deliver(LinkChannel::Video, 4.9), 4.95);
  EXPECT_DOUBLE_EQ(*link.deliver(LinkChannel::Video, 5.2), 6.0);
  EXPECT_DOUBLE_EQ(*link.deliver(LinkChannel::Video, 5.9), 6.0);
  EXPECT_DOUBLE_EQ(*link.deliver(LinkChannel::Video, 6.0), 6.05);
}

TEST(LinkModel, ParsesAndValidatesScriptedFaults) {
  auto o = parseLinkOutages("10:3, 25.5:1:video+navdata");
  ASSERT_TRUE(o.ok());
  ASSERT_EQ(o.value().size(), 2u);
  EXPECT_EQ(o.value()[0].channels, kAllLinkChannels);
  EXPECT_EQ(o.value()[1].channels,
            static_cast<unsigned>(LinkChannel::Video) | static_cast<unsigned>(LinkChannel::Navdata));
  EXPECT_FALSE(parseLinkOutages("10").ok());
  EXPECT_FALSE(parseLinkOutages("10:-1").ok());
  auto bad = parseLinkOutages("1:2:radio");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("radio"), std::string::npos);
  EXPECT_TRUE(parseLinkOutages("").ok());
  EXPECT_TRUE(parseVideoStalls("3:1").ok());
  EXPECT_FALSE(parseVideoStalls("3:1:video").ok());
  LinkParams p;
  p.video_delay = 3.0;
  auto e = validateLinkParams(p);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->field, "video_delay");
  p.video_delay = 1.0;
  EXPECT_FALSE(validateLinkParams(p).has_value());
}
