// The replay page's data: what a run holds, escaped so that no name or summary can end the
// script or the title early, and a long run thinned to a bounded page.
#include <string>

#include <gtest/gtest.h>

#include "fleetrhc/viz/replay.h"

namespace fleetrhc {
namespace {

RunTrace TwoVehicles(int samples) {
  RunTrace t;
  t.names = {"a</script><b>", "plain"};
  t.title = "run <1> & \"2\"";
  t.positions.resize(2);
  t.headings.resize(2);
  t.roles.resize(2);
  for (int s = 0; s < samples; ++s) {
    t.times.push_back(0.1 * s);
    for (int i = 0; i < 2; ++i) {
      t.positions[i].emplace_back(s * 1.0, i * 10.0);
      t.headings[i].push_back(0.0);
      t.roles[i].push_back(VehicleRole::kMember);
    }
  }
  t.terminal_set_center = Eigen::Vector2d::Zero();
  t.terminal_set_radius = 150.0;
  t.rho_min = 4.0;
  return t;
}

size_t Count(const std::string& text, const std::string& needle) {
  size_t n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

TEST(ReplayHtmlTest, EscapesNamesTitleAndSummary) {
  const std::string page = ReplayHtml(TwoVehicles(3), R"({"scenario": "x</script>y", "steps": 1})");
  EXPECT_EQ(Count(page, "</script>"), 1u);  // the page's own
  EXPECT_NE(page.find("run &lt;1&gt; &amp; &quot;2&quot;"), std::string::npos);
  EXPECT_NE(page.find("\"a\\u003c/script>\\u003cb>\""), std::string::npos);
  EXPECT_NE(page.find("\"S\":[0.000,0.000,150.000]"), std::string::npos);
  EXPECT_NE(page.find("\"numbers\":{\"scenario\": \"x\\u003c/script>y\", \"steps\": 1}"),
            std::string::npos);
  EXPECT_NE(page.find("\"x\":[[0.000,1.000,2.000],[0.000,1.000,2.000]]"), std::string::npos);
  EXPECT_EQ(page.find("@DATA@"), std::string::npos);
  EXPECT_EQ(page.find("@TITLE@"), std::string::npos);
}

TEST(ReplayHtmlTest, ALongRunIsThinnedKeepingItsEnds) {
  const std::string page = ReplayHtml(TwoVehicles(100000), "{}");
  const size_t times = page.find("\"times\":[");
  ASSERT_NE(times, std::string::npos);
  const std::string list = page.substr(times, page.find(']', times) - times);
  EXPECT_LE(Count(list, ","), 4000u);
  EXPECT_GE(Count(list, ","), 3000u);
  EXPECT_NE(list.find("[0.000,"), std::string::npos);
  EXPECT_NE(list.find(",9999.900"), std::string::npos);  // the last sample, t = 9999.9 s
  EXPECT_LT(page.size(), 1000000u);
}

}  // namespace
}  // namespace fleetrhc
