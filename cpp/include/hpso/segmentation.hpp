//! \file segmentation.hpp
//! Colour segmentation of a top-down (or camera) BGR image into an obstacle mask, by HSV
//! ranges per obstacle class, with morphological clean-up.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hpso {

//! Obstacle classes of the FIRA obstacle run (FIRA_RULES.md). Values are the class ids
//! written into SegmentationResult::class_map.
enum class ObstacleClass : std::uint8_t { None = 0, Wall = 1, Gate = 2, Hole = 3 };

//! One box in OpenCV's HSV space (H in [0, 180), S and V in [0, 256)), bounds inclusive.
struct HsvRange {
    int h_lo = 0, h_hi = 179;
    int s_lo = 0, s_hi = 255;
    int v_lo = 0, v_hi = 255;
};

//! A class and the union of the HSV boxes that select it.
struct ColourClass {
    ObstacleClass id = ObstacleClass::None;
    std::vector<HsvRange> ranges;
};

struct SegmentationConfig {
    //! Checked in order; a pixel takes the first class that claims it. Defaults: FIRA blue
    //! walls, red gate (hue wraps at 180, hence two boxes), yellow hole on green carpet.
    std::vector<ColourClass> classes = fira_colours();
    int open_radius = 1;   //!< opening (speckle removal) radius in px, 0..100; 0 disables
    int close_radius = 2;  //!< closing (gap filling) radius in px, 0..100; 0 disables
    int min_area = 0;      //!< components smaller than this (px) are dropped; 0 keeps all

    static std::vector<ColourClass> fira_colours();
    void validate() const;  //!< throws InvalidArgument naming the bad field
};

struct SegmentationResult {
    int height = 0, width = 0;
    std::vector<std::uint8_t> mask;       //!< H x W, 1 obstacle, 0 free
    std::vector<std::uint8_t> class_map;  //!< H x W ObstacleClass ids
    //! Class of each 8-connected obstacle, in the label order ObstacleMap gives the mask
    //! (majority of its pixels' classes).
    std::vector<ObstacleClass> obstacle_classes;
};

//! Segments `height` x `width` BGR pixels (3 bytes each, rows `row_stride` bytes apart).
[[nodiscard]] SegmentationResult segment_colours(const std::uint8_t* bgr, int height, int width,
                                                 std::ptrdiff_t row_stride,
                                                 const SegmentationConfig& config = {});

[[nodiscard]] std::string to_string(ObstacleClass id);

}  // namespace hpso
