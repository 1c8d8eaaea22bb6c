#include <catch2/catch.hpp>
#include <lfmcts/highway/ring_buffer.hpp>

using lfmcts::highway::CapacityError;
using lfmcts::highway::RingBuffer;

TEST_CASE("ring buffer: push, pop and wrap around keep logical order", "[highway][ring]") {
  RingBuffer<int> rb(3);
  REQUIRE(rb.capacity() == 3);
  rb.push_back(1);
  rb.push_back(2);
  rb.push_back(3);
  REQUIRE(rb.full());
  rb.pop_front();
  rb.push_back(4);  // wraps to physical slot 0
  REQUIRE(rb.size() == 3);
  CHECK(rb[0] == 2);
  CHECK(rb[1] == 3);
  CHECK(rb[2] == 4);
  CHECK(rb.front() == 2);
  CHECK(rb.back() == 4);
  rb.pop_front();
  rb.pop_front();
  rb.pop_front();
  CHECK(rb.empty());
}

TEST_CASE("ring buffer: pushing past capacity is a CapacityError", "[highway][ring]") {
  RingBuffer<int> rb(2);
  rb.push_back(1);
  rb.push_back(2);
  REQUIRE_THROWS_AS(rb.push_back(3), CapacityError);
  REQUIRE_THROWS_WITH(rb.push_back(3), Catch::Contains("capacity 2 exceeded"));
  CHECK(rb.size() == 2);  // unchanged
  REQUIRE_THROWS(RingBuffer<int>(0));
}

TEST_CASE("ring buffer: sort_by is a stable sort across the wrap", "[highway][ring]") {
  RingBuffer<std::pair<int, int>> rb(5);
  rb.push_back({0, 0});
  rb.push_back({0, 1});
  rb.pop_front();
  rb.pop_front();  // head now at slot 2
  for (auto p : {std::pair{3, 0}, {1, 1}, {3, 2}, {2, 3}, {1, 4}}) rb.push_back(p);
  rb.sort_by([](const auto& a, const auto& b) { return a.first > b.first; });
  const std::pair<int, int> expected[] = {{3, 0}, {3, 2}, {2, 3}, {1, 1}, {1, 4}};
  for (std::size_t i = 0; i < 5; ++i) CHECK(rb[i] == expected[i]);
}
