#pragma once
/// @file replay_viewer.hpp
/// Kept for one release: the viewer's page is lfmcts/replay/viewer.hpp, generated from
/// assets/replay/ (lfmcts::replay::viewer_page(), lfmcts::replay::viewer_data_marker).
#include <string_view>

#include "../replay/viewer.hpp"

namespace lfmcts::highway {

[[deprecated(
    "use lfmcts::replay::viewer_data_marker (lfmcts/replay/viewer.hpp)")]] inline constexpr std::
    string_view replay_viewer_data_marker = replay::viewer_data_marker;

[[deprecated(
    "use lfmcts::replay::viewer_page() (lfmcts/replay/viewer.hpp)")]] inline const std::string_view
    replay_viewer_html = replay::viewer_page();

}  // namespace lfmcts::highway
