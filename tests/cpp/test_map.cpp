#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <vector>

#include "components.hpp"
#include "distance_map.hpp"
#include "helpers.hpp"
#include "hpso/limits.hpp"
#include "hpso/problem.hpp"
#include "hpso/segmentation.hpp"

using namespace hpso;
using hpso::test::map_with;

TEST_CASE("components: area, centroid and bounding box of two rectangles") {
    const ObstacleMap map = map_with(20, 30, {{2, 3, 6, 5}, {10, 10, 13, 19}});
    REQUIRE(map.obstacles().size() == 2);
    const Obstacle& a = map.obstacles()[0];
    CHECK(a.area == 8);
    CHECK(a.centroid.x() == doctest::Approx(3.5));
    CHECK(a.centroid.y() == doctest::Approx(3.5));
    CHECK(a.width == 4);
    CHECK(a.height == 2);
    const Obstacle& b = map.obstacles()[1];
    CHECK(b.area == 27);
    CHECK(b.centroid.x() == doctest::Approx(11.0));
    CHECK(b.centroid.y() == doctest::Approx(14.0));
    CHECK(map.labels()[3 * 30 + 2] == 1);
    CHECK(map.labels()[0] == 0);
    CHECK(map.obstacle_pixels() == 35);
}

TEST_CASE("components are 8-connected") {
    const ObstacleMap map = map_with(5, 5, {{1, 1, 2, 2}, {2, 2, 3, 3}});
    CHECK(map.obstacles().size() == 1);
}

TEST_CASE("distance map is the exact Euclidean distance to the nearest obstacle pixel") {
    const ObstacleMap map = map_with(40, 40, {{20, 20, 21, 21}});
    const auto& d = map.distance();
    CHECK(d[20 * 40 + 20] == 0.0f);
    CHECK(d[20 * 40 + 25] == doctest::Approx(5.0));
    CHECK(d[24 * 40 + 23] == doctest::Approx(5.0));  // 3-4-5
    CHECK(d[0] == doctest::Approx(std::sqrt(800.0)).epsilon(1e-4));
}

TEST_CASE("distance map: the float square root of the exact squared distance, on any map") {
    // Brute force over every obstacle pixel (and, with the edge an obstacle, the ring of pixel
    // centres just beyond the edge) against the map's distances, compared exactly.
    hpso::test::Rng rng{77};
    const std::vector<std::array<int, 2>> sizes = {{23, 37}, {1, 50}, {50, 1}, {31, 31}, {2, 2}};
    for (const auto& [height, width] : sizes) {
        for (const double density : {0.0, 0.002, 0.03, 0.3, 1.0}) {
            std::vector<std::uint8_t> bitmap(static_cast<std::size_t>(height * width));
            for (auto& v : bitmap) v = rng.uniform() < density ? 1 : 0;
            for (const MapEdge edge : {MapEdge::Obstacle, MapEdge::Free}) {
                const ObstacleMap map = ObstacleMap::from_vector(bitmap, height, width, 0.01, edge);
                CAPTURE(height);
                CAPTURE(width);
                CAPTURE(density);
                bool any = false;
                for (int y = 0; y < height; ++y) {
                    for (int x = 0; x < width; ++x) {
                        std::int64_t best = std::numeric_limits<std::int64_t>::max();
                        for (int v = -1; v <= height; ++v) {
                            for (int u = -1; u <= width; ++u) {
                                const bool inside = u >= 0 && v >= 0 && u < width && v < height;
                                const bool obstacle =
                                    inside ? bitmap[static_cast<std::size_t>(v * width + u)] != 0
                                           : edge == MapEdge::Obstacle;
                                if (!obstacle) continue;
                                const std::int64_t dx = x - u, dy = y - v;
                                best = std::min(best, dx * dx + dy * dy);
                            }
                        }
                        const float expected =
                            best == std::numeric_limits<std::int64_t>::max()
                                ? std::numeric_limits<float>::infinity()
                                : static_cast<float>(std::sqrt(static_cast<double>(best)));
                        const float got = map.distance()[static_cast<std::size_t>(y * width + x)];
                        any = any || got != expected;
                        if (got != expected) CHECK(got == expected);
                    }
                }
                CHECK_FALSE(any);
            }
        }
    }
}

TEST_CASE("a map without obstacles has infinite distances") {
    const ObstacleMap map = map_with(3, 4, {});
    CHECK(map.obstacles().empty());
    CHECK(std::isinf(map.distance()[5]));
}

TEST_CASE("bad maps are rejected, not crashed on") {
    CHECK_THROWS_AS(ObstacleMap::from_vector({}, 0, 0), InvalidArgument);
    CHECK_THROWS_AS(ObstacleMap::from_vector({0, 0}, 1, 2, -1.0), InvalidArgument);
    CHECK_THROWS_AS(ObstacleMap::from_vector({0, 0}, 1, 2, NAN), InvalidArgument);
    CHECK_THROWS_AS(ObstacleMap::from_vector({0, 0, 0}, 1, 2), InvalidArgument);
}

TEST_CASE("problem validation names the bad member") {
    const ObstacleMap map = map_with(10, 10, {});
    Problem p = Problem::with_default_segments(map, 4.0);
    CHECK_NOTHROW(p.validate());
    CHECK(p.start.a.y() == 9.0);
    CHECK(p.finish.b.x() == 9.0);
    p.finish.b = Vec2(12.0, 0.0);
    CHECK_THROWS_WITH_AS(p.validate(), doctest::Contains("finish"), InvalidArgument);
    p = Problem::with_default_segments(map, -1.0);
    CHECK_THROWS_WITH_AS(p.validate(), doctest::Contains("safety_width"), InvalidArgument);
}

TEST_CASE("segmentation separates FIRA colours and labels obstacles like the map") {
    const int h = 40, w = 60;
    std::vector<std::uint8_t> bgr(static_cast<std::size_t>(h * w * 3));
    auto paint = [&](int x0, int y0, int x1, int y1, std::uint8_t b, std::uint8_t g,
                     std::uint8_t r) {
        for (int y = y0; y < y1; ++y) {
            for (int x = x0; x < x1; ++x) {
                auto* px = &bgr[static_cast<std::size_t>((y * w + x) * 3)];
                px[0] = b, px[1] = g, px[2] = r;
            }
        }
    };
    paint(0, 0, w, h, 40, 140, 40);      // carpet
    paint(5, 5, 25, 10, 200, 80, 20);    // wall
    paint(30, 20, 55, 26, 30, 30, 200);  // gate
    paint(8, 25, 20, 35, 30, 220, 230);  // hole
    const SegmentationResult s = segment_colours(bgr.data(), h, w, w * 3);
    const ObstacleMap map = ObstacleMap::from_vector(s.mask, h, w, 0.01, MapEdge::Free);
    REQUIRE(map.obstacles().size() == 3);
    REQUIRE(s.obstacle_classes.size() == 3);
    for (std::size_t i = 0; i < 3; ++i) {
        const Obstacle& o = map.obstacles()[i];
        const auto cx = static_cast<int>(std::lround(o.centroid.x()));
        const auto cy = static_cast<int>(std::lround(o.centroid.y()));
        const auto expected = cx < 25 && cy < 12   ? ObstacleClass::Wall
                              : cx > 28            ? ObstacleClass::Gate
                                                   : ObstacleClass::Hole;
        CHECK(s.obstacle_classes[i] == expected);
    }
    CHECK(s.mask[0] == 0);
    CHECK(s.class_map[static_cast<std::size_t>(22 * w + 40)] ==
          static_cast<std::uint8_t>(ObstacleClass::Gate));
}

TEST_CASE("maps and images beyond kMaxMapPixels are refused before anything is read") {
    const std::uint8_t byte = 0;  // never read: the size check comes first
    CHECK_THROWS_WITH_AS(ObstacleMap(&byte, 1, 1 << 27, 1 << 27, 0.01),
                         doctest::Contains("above the limit of 67108864 (kMaxMapPixels"),
                         InvalidArgument);
    CHECK_THROWS_AS(ObstacleMap(&byte, 1 << 14, 1 << 14, 1 << 14, 0.01), InvalidArgument);
    CHECK_THROWS_AS((void)segment_colours(&byte, 1 << 14, 1 << 14, 3 << 14), InvalidArgument);
    CHECK_THROWS_WITH_AS(require_map_size(std::int64_t{1} << 32, 10, "bitmap"),
                         doctest::Contains("bitmap of 4294967296 x 10 pixels"), InvalidArgument);
    CHECK_NOTHROW(require_map_size(1, std::int64_t{1} << 26, "bitmap"));
}

TEST_CASE("with the edge an obstacle the distance map measures to the pixels beyond the edge") {
    const ObstacleMap framed = map_with(20, 30, {{20, 5, 22, 7}}, MapEdge::Obstacle);
    const ObstacleMap open = framed.with_edge(MapEdge::Free);
    CHECK(framed.edge() == MapEdge::Obstacle);
    CHECK(open.edge() == MapEdge::Free);
    const auto& d = framed.distance();
    const auto& e = open.distance();
    for (int y = 0; y < 20; ++y) {
        for (int x = 0; x < 30; ++x) {
            const double edge = std::min({x + 1, y + 1, 30 - x, 20 - y});
            const auto i = static_cast<std::size_t>(y * 30 + x);
            CHECK(d[i] == doctest::Approx(std::min<double>(edge, e[i])).epsilon(1e-4));
        }
    }
    // No obstacle at all: the edge alone, never infinite.
    CHECK(map_with(3, 4, {}, MapEdge::Obstacle).distance()[5] == doctest::Approx(2.0));
    // The origin is carried, shared data and all, and checked.
    const ObstacleMap placed = framed.with_origin({-1.5, 2.0, 0.25});
    CHECK(placed.origin().x == -1.5);
    CHECK(placed.distance().data() == framed.distance().data());
    CHECK(framed.with_edge(MapEdge::Free).with_edge(MapEdge::Obstacle).obstacles().size() == 1);
    CHECK_THROWS_AS((void)framed.with_origin({NAN, 0.0, 0.0}), InvalidArgument);
}

TEST_CASE("components by runs equal OpenCV's: labels, order, statistics and centroid doubles") {
    // Random maps of specks, blocks and diagonal chains (which join only at corners), of
    // odd and even sizes, in padded rows.
    hpso::test::Rng rng{777};
    const std::vector<std::array<int, 2>> sizes = {{1, 1}, {1, 17}, {17, 1}, {2, 2}, {3, 5},
                                                   {8, 9}, {31, 64}, {64, 33}, {97, 120}};
    int checked = 0;
    for (const auto& [height, width] : sizes) {
        for (const double density : {0.0, 0.03, 0.2, 0.45, 0.6, 1.0}) {
            for (int repeat = 0; repeat < 4; ++repeat) {
                const int stride = width + 3;
                std::vector<std::uint8_t> raw(static_cast<std::size_t>(height * stride), 5);
                auto at = [&](int y, int x) -> std::uint8_t& {
                    return raw[static_cast<std::size_t>(y * stride + x)];
                };
                for (int y = 0; y < height; ++y) {
                    for (int x = 0; x < width; ++x) at(y, x) = rng.uniform() < density ? 200 : 0;
                }
                for (int block = 0; block < repeat * 3; ++block) {
                    const int x0 = static_cast<int>(rng.uniform() * width);
                    const int y0 = static_cast<int>(rng.uniform() * height);
                    const int side = 1 + static_cast<int>(rng.uniform() * 9);
                    const bool chain = rng.uniform() < 0.5;
                    for (int k = 0; k < side; ++k) {
                        for (int m = 0; m < (chain ? 1 : side); ++m) {
                            const int y = y0 + k, x = chain ? x0 + (block % 2 == 0 ? k : -k) : x0 + m;
                            if (y < height && x >= 0 && x < width) at(y, x) = 1;
                        }
                    }
                }
                std::vector<std::int32_t> labels(static_cast<std::size_t>(height * width), 0);
                std::vector<std::int32_t> reference_labels(labels.size(), -1);
                const std::vector<Obstacle> reference = detail::label_components_reference(
                    raw.data(), height, width, stride, reference_labels.data());
                const std::vector<Obstacle> obstacles =
                    detail::label_components(raw.data(), height, width, stride, labels.data());
                CAPTURE(height);
                CAPTURE(width);
                CAPTURE(density);
                CHECK(labels == reference_labels);
                REQUIRE(obstacles.size() == reference.size());
                for (std::size_t i = 0; i < obstacles.size(); ++i) {
                    const Obstacle& a = obstacles[i];
                    const Obstacle& b = reference[i];
                    CHECK((a.label == b.label && a.area == b.area && a.x == b.x && a.y == b.y &&
                           a.width == b.width && a.height == b.height &&
                           a.centroid.x() == b.centroid.x() && a.centroid.y() == b.centroid.y()));
                }
                checked += static_cast<int>(obstacles.size());
            }
        }
    }
    CHECK(checked > 3000);
}

TEST_CASE("row counts, summed-area table, labels and distances against a plain recount") {
    // Any nonzero byte is an obstacle: a map of 0/1/7/255 bytes in padded rows equals the
    // map of its 0/1 copy, and its tables equal a straightforward count.
    hpso::test::Rng rng{4242};
    const std::vector<std::array<int, 2>> sizes = {{1, 1}, {1, 9}, {9, 1}, {7, 8}, {33, 70}, {61, 17}};
    for (const auto& [height, width] : sizes) {
        for (const double density : {0.0, 0.01, 0.2, 0.7, 1.0}) {
            const int stride = width + 5;
            std::vector<std::uint8_t> raw(static_cast<std::size_t>(height * stride), 0);
            std::vector<std::uint8_t> plain(static_cast<std::size_t>(height * width), 0);
            for (int y = 0; y < height; ++y) {
                for (int x = 0; x < width; ++x) {
                    const double u = rng.uniform();
                    const std::uint8_t value = u < density ? (u < density / 3 ? 1 : u < 2 * density / 3 ? 7 : 255) : 0;
                    raw[static_cast<std::size_t>(y * stride + x)] = value;
                    plain[static_cast<std::size_t>(y * width + x)] = value != 0 ? 1 : 0;
                }
                // Bytes between rows are never read as pixels.
                for (int x = width; x < stride; ++x) raw[static_cast<std::size_t>(y * stride + x)] = 9;
            }
            for (const MapEdge edge : {MapEdge::Obstacle, MapEdge::Free}) {
                CAPTURE(height);
                CAPTURE(width);
                CAPTURE(density);
                const ObstacleMap map(raw.data(), height, width, stride, 0.01, nullptr, edge);
                const ObstacleMap reference = ObstacleMap::from_vector(plain, height, width, 0.01, edge);
                CHECK(map.labels() == reference.labels());
                REQUIRE(map.obstacles().size() == reference.obstacles().size());
                for (std::size_t i = 0; i < map.obstacles().size(); ++i) {
                    const Obstacle& a = map.obstacles()[i];
                    const Obstacle& b = reference.obstacles()[i];
                    CHECK((a.label == b.label && a.area == b.area && a.x == b.x && a.y == b.y &&
                           a.width == b.width && a.height == b.height &&
                           a.centroid.x() == b.centroid.x() && a.centroid.y() == b.centroid.y()));
                }
                CHECK(std::memcmp(map.distance().data(), reference.distance().data(),
                                  map.distance().size() * sizeof(float)) == 0);
                const auto w1 = static_cast<std::size_t>(width + 1);
                std::vector<std::int32_t> prefix(static_cast<std::size_t>(height) * w1, 0);
                std::vector<std::int32_t> integral(static_cast<std::size_t>(height + 1) * w1, 0);
                std::int64_t total = 0;
                for (int y = 0; y < height; ++y) {
                    for (int x = 0; x < width; ++x) {
                        const int v = plain[static_cast<std::size_t>(y * width + x)];
                        total += v;
                        prefix[y * w1 + x + 1] = prefix[y * w1 + x] + v;
                    }
                    for (std::size_t x = 0; x < w1; ++x) integral[(y + 1) * w1 + x] = integral[y * w1 + x] + prefix[y * w1 + x];
                }
                CHECK(map.row_prefix() == prefix);
                CHECK(map.integral() == integral);
                CHECK(map.obstacle_pixels() == total);
            }
        }
    }
}

namespace {

// The map's own distance transform against OpenCV's (detail::distance_map_reference), bit
// for bit, under both edge rules; `stride` >= width exercises padded rows.
void check_distance_matches_reference(const std::vector<std::uint8_t>& bitmap, int height,
                                      int width, std::ptrdiff_t stride) {
    const auto pixels = static_cast<std::size_t>(height) * static_cast<std::size_t>(width);
    for (const MapEdge edge : {MapEdge::Obstacle, MapEdge::Free}) {
        std::vector<float> fast(pixels, -1.0f), reference(pixels, -2.0f);
        detail::distance_map(bitmap.data(), height, width, stride, edge, fast.data());
        detail::distance_map_reference(bitmap.data(), height, width, stride, edge,
                                       reference.data());
        std::size_t differing = 0;
        for (std::size_t i = 0; i < pixels; ++i) {
            if (std::memcmp(&fast[i], &reference[i], sizeof(float)) != 0) ++differing;
        }
        CAPTURE(height);
        CAPTURE(width);
        CAPTURE(static_cast<int>(edge));
        CHECK(differing == 0);
        // Bands of rows transformed apart give the same floats, and so does the map, whose
        // construction splits the rows between its two tasks.
        if (detail::distance_map_by_rows(bitmap.data(), height, width, stride, edge)) {
            std::vector<float> banded(pixels, -3.0f);
            const int cuts[] = {0, height / 5, height / 3, (2 * height) / 3, height};
            for (std::size_t b = 0; b + 1 < std::size(cuts); ++b) {
                detail::distance_map_rows(bitmap.data(), height, width, stride, edge,
                                          banded.data(), cuts[b], cuts[b + 1]);
            }
            CHECK(std::memcmp(banded.data(), fast.data(), pixels * sizeof(float)) == 0);
        }
        const ObstacleMap map(bitmap.data(), height, width, stride, 0.01, nullptr, edge);
        CHECK(std::memcmp(map.distance().data(), fast.data(), pixels * sizeof(float)) == 0);
    }
}

}  // namespace

TEST_CASE("distance map: bit for bit OpenCV's exact transform on random and edge-case maps") {
    hpso::test::Rng rng{2024};
    const std::vector<std::array<int, 2>> sizes = {{1, 1},   {1, 2},    {2, 1},    {1, 97},
                                                   {97, 1},  {3, 3},    {64, 64},  {127, 45},
                                                   {45, 300}, {465, 350}};
    for (const auto& [height, width] : sizes) {
        for (const double density : {0.0, 0.0005, 0.01, 0.1, 0.5, 0.97, 1.0}) {
            const int stride = width + (density > 0.3 ? 3 : 0);
            std::vector<std::uint8_t> bitmap(static_cast<std::size_t>(height * stride), 0);
            for (auto& v : bitmap) v = rng.uniform() < density ? (rng.uniform() < 0.5 ? 1 : 255) : 0;
            CAPTURE(density);
            check_distance_matches_reference(bitmap, height, width, stride);
        }
    }
    // Shapes whose parabolas tie or reach far: a cross of lines, a lone pixel in a corner,
    // a diagonal, a checkerboard, a ring of rectangles.
    const int h = 61, w = 83;
    std::vector<std::vector<std::uint8_t>> shapes(6, std::vector<std::uint8_t>(h * w, 0));
    auto at = [w](int x, int y) { return static_cast<std::size_t>(y * w + x); };
    for (int x = 0; x < w; ++x) shapes[0][at(x, 30)] = 1;
    for (int y = 0; y < h; ++y) shapes[0][at(41, y)] = 1;
    shapes[1][at(0, 0)] = 1;
    shapes[2][at(w - 1, h - 1)] = 1;
    for (int y = 0; y < h; ++y) shapes[3][at(y, y)] = 1;
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            shapes[4][at(x, y)] = (x + y) % 2 == 0 ? 1 : 0;
            const bool ring = (x > 5 && x < 77 && (y == 6 || y == 54)) || (y > 5 && y < 55 && (x == 6 || x == 76));
            shapes[5][at(x, y)] = ring && (x * 7 + y * 3) % 11 != 0 ? 1 : 0;
        }
    }
    for (const auto& shape : shapes) check_distance_matches_reference(shape, h, w, w);
    // The largest distances the own transform handles (a squared distance just below 2^24),
    // and maps just beyond, where OpenCV's transform is used.
    CHECK(detail::distance_map_exact_in_float(1, 4094));
    CHECK_FALSE(detail::distance_map_exact_in_float(1, 4095));
    CHECK_FALSE(detail::distance_map_exact_in_float(3000, 3000));
    for (const int width : {4094, 4095}) {
        std::vector<std::uint8_t> line(static_cast<std::size_t>(width), 0);
        line[0] = 1;
        check_distance_matches_reference(line, 1, width, width);
        check_distance_matches_reference(line, width, 1, 1);
    }
}
