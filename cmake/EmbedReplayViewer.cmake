# Embeds the replay viewer (assets/replay/viewer.html, viewer.css, viewer.js) into a C++ header:
# the page, with each "/*@LFMCTS_INCLUDE <file>@*/" line of viewer.html replaced by that file,
# as raw string pieces of at most 15000 bytes (below MSVC's 16 KB limit for one literal), split
# after a newline. The generated header is committed (include/lfmcts/replay/viewer.hpp), so
# header-only users need no build step; the build makes a fresh one and a test compares them.
#
#   cmake -DASSETS=<dir> -DOUT=<header> -P EmbedReplayViewer.cmake     writes OUT
#   cmake -DASSETS=<dir> -DCHECK=<header> -P EmbedReplayViewer.cmake   fails unless CHECK is
#                                                                       what it would write
cmake_minimum_required(VERSION 3.20)
if(NOT DEFINED ASSETS OR (NOT DEFINED OUT AND NOT DEFINED CHECK))
  message(FATAL_ERROR "EmbedReplayViewer.cmake: give -DASSETS=<dir> and -DOUT=<header> or -DCHECK=<header>")
endif()

file(READ "${ASSETS}/viewer.html" page)
foreach(asset viewer.css viewer.js)
  set(marker "/*@LFMCTS_INCLUDE ${asset}@*/\n")
  string(FIND "${page}" "${marker}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "EmbedReplayViewer.cmake: ${ASSETS}/viewer.html has no line /*@LFMCTS_INCLUDE ${asset}@*/")
  endif()
  file(READ "${ASSETS}/${asset}" body)
  string(REPLACE "${marker}" "${body}" page "${page}")
endforeach()
set(delimiter "lfmcts_html")
string(FIND "${page}" ")${delimiter}\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "EmbedReplayViewer.cmake: the page contains )${delimiter}\", the raw strings' end")
endif()

# The pieces: up to 15000 bytes each, ending after a newline.
set(pieces "")
string(LENGTH "${page}" left)
set(rest "${page}")
while(left GREATER 0)
  if(left LESS_EQUAL 15000)
    set(piece "${rest}")
    set(rest "")
  else()
    string(SUBSTRING "${rest}" 0 15000 window)
    string(FIND "${window}" "\n" cut REVERSE)
    if(cut EQUAL -1)
      message(FATAL_ERROR "EmbedReplayViewer.cmake: a line of the page is longer than 15000 bytes")
    endif()
    math(EXPR cut "${cut} + 1")
    string(SUBSTRING "${rest}" 0 ${cut} piece)
    string(SUBSTRING "${rest}" ${cut} -1 rest)
  endif()
  string(APPEND pieces "    R\"${delimiter}(${piece})${delimiter}\",\n")
  string(LENGTH "${rest}" left)
endwhile()

set(header "#pragma once
/// @file viewer.hpp
/// The replay viewer's page (docs/highway.md, section Replay): HTML, CSS and JavaScript inline,
/// no network, no library. GENERATED from assets/replay/viewer.html, viewer.css and viewer.js by
/// cmake/EmbedReplayViewer.cmake: do not edit. Edit the assets, then run
/// `cmake --build build/release --target update_replay_viewer_header` (the test
/// \"replay: the committed viewer header is current\" fails until then).
///
/// write_replay_html (replay.hpp) puts the run's data at viewer_data_marker. For tests and
/// scripts the page reads URL parameters (t, x, window, follow, speed, play, smooth, keys,
/// click, dump, probes, bench) and exposes window.replayState(); see viewer.js.

#include <string>
#include <string_view>

namespace lfmcts::replay {

/// The page in pieces of at most 15000 bytes (one string literal each), in order.
inline constexpr std::string_view viewer_page_pieces[] = {
${pieces}};

/// Where the data JSON goes in the page.
inline constexpr std::string_view viewer_data_marker = \"/*@LFMCTS_REPLAY_DATA@*/\";

/// The page: the pieces joined (once, on first use).
inline const std::string& viewer_page() {
  static const std::string page = [] {
    std::string s;
    for (const std::string_view piece : viewer_page_pieces) s += piece;
    return s;
  }();
  return page;
}

}  // namespace lfmcts::replay
")

if(DEFINED CHECK)
  file(READ "${CHECK}" committed)
  if(NOT committed STREQUAL header)
    message(FATAL_ERROR "${CHECK} is out of date with ${ASSETS}: run `cmake --build <build dir> --target update_replay_viewer_header` and commit it")
  endif()
  message(STATUS "${CHECK} is current")
else()
  file(WRITE "${OUT}" "${header}")
endif()
