// The spellings kept for one release still compile and mean the new ones: the old headers
// lfmcts/highway/replay.hpp and replay_viewer.hpp, and their deprecated names.
#include <catch2/catch.hpp>
#include <lfmcts/highway/replay.hpp>
#include <lfmcts/highway/replay_viewer.hpp>
#include <string_view>

TEST_CASE("replay: the old header and viewer names still compile and give the new page",
          "[highway][replay]") {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
  const std::string_view html = lfmcts::highway::replay_viewer_html;
  const std::string_view marker = lfmcts::highway::replay_viewer_data_marker;
#pragma GCC diagnostic pop
  CHECK(html == lfmcts::replay::viewer_page());
  CHECK(marker == lfmcts::replay::viewer_data_marker);
  CHECK(html.find(marker) != std::string_view::npos);  // the data goes in one place
  CHECK(html.rfind("<!DOCTYPE html>", 0) == 0);
  // The pieces are string literals under MSVC's 16 KB limit; the page is their concatenation.
  std::size_t total = 0;
  for (const std::string_view piece : lfmcts::replay::viewer_page_pieces) {
    CHECK(piece.size() <= 15000);
    total += piece.size();
  }
  CHECK(total == html.size());
  lfmcts::highway::ReplayBuilder builder;  // the types, through the old header
  CHECK(builder.frames() == 0);
}
