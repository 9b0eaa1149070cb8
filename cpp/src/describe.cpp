// to_string for the config and result structs (describe.hpp): the described ones from their
// member lists, the others by hand.
#include "hpso/describe.hpp"

#include <charconv>
#include <cmath>

namespace hpso {

std::string value_text(double value) {
    char buffer[64];
    const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
    std::string text = error == std::errc{} ? std::string(buffer, end) : std::string("nan");
    // Python writes integral doubles with ".0"; inf and nan as they are.
    if (std::isfinite(value) && text.find_first_of(".e") == std::string::npos) text += ".0";
    return text;
}

std::string value_text(bool value) { return value ? "True" : "False"; }
std::string value_text(int value) { return std::to_string(value); }
std::string value_text(std::int64_t value) { return std::to_string(value); }
std::string value_text(std::uint64_t value) { return std::to_string(value); }

std::string value_text(const std::vector<int>& values) {
    std::string text = "[";
    for (std::size_t k = 0; k < values.size(); ++k) {
        text += (k ? ", " : "") + std::to_string(values[k]);
    }
    return text + "]";
}

std::string value_text(const std::string& text) {
    std::string quoted = "'";
    for (const char c : text) {
        if (c == '\'' || c == '\\') quoted += '\\';
        quoted += c;
    }
    return quoted + "'";
}

std::string value_text(const Vec2& point) {
    return "(" + value_text(point.x()) + ", " + value_text(point.y()) + ")";
}

std::string to_string(const PsoParams& value) { return describe(value); }
std::string to_string(const GsaParams& value) { return describe(value); }
std::string to_string(const GaParams& value) { return describe(value); }
std::string to_string(const FuzzyConfig& value) { return describe(value); }
std::string to_string(const RefineConfig& value) { return describe(value); }
std::string to_string(const CorridorConfig& value) { return describe(value); }
std::string to_string(const PotentialFieldConfig& value) { return describe(value); }
std::string to_string(const FitnessConfig& value) { return describe(value); }
std::string to_string(const OptimalOptions& value) { return describe(value); }
std::string to_string(const PlannerConfig& value) { return describe(value); }
std::string to_string(const FitnessResult& value) { return describe(value); }
std::string to_string(const RefineStats& value) { return describe(value); }
std::string to_string(const CorridorStats& value) { return describe(value); }
std::string to_string(const IterationStats& value) { return describe(value); }

std::string to_string(const PlanResult& r) {
    std::string text = "PlanResult(method='" + std::string(method_name(r.method)) + "', status='" +
                       status_name(r.status) + "', fitness=" + value_text(r.best.fitness) +
                       ", length=" + value_text(r.best.length) +
                       ", collision_free=" + value_text(r.best.collision_free) +
                       ", vertices=" + value_text(static_cast<int>(r.path.rows())) +
                       ", iterations=" + value_text(r.iterations) +
                       ", restarts=" + value_text(r.restarts) +
                       ", evaluations=" + value_text(r.evaluations);
    if (r.reach && *r.reach != Reach::Joined) {
        text += ", reach='" + std::string(reach_name(*r.reach)) + "'";
    }
    if (r.free_route != RouteSearch::NotNeeded) {
        text += ", free_route='" + std::string(route_search_name(r.free_route)) + "'";
    }
    if (r.unrefined_path.rows() > 0) {
        text += ", unrefined_length=" + value_text(r.unrefined.length) +
                ", refine_candidates=" + value_text(r.refine_candidates);
    }
    if (r.corridor_stats.cell > 0) {
        text += ", corridor_found=" + value_text(r.corridor_stats.found) +
                ", corridor_seeded=" + value_text(r.corridor_seeded);
    }
    return text + ", wall_ms=" + value_text(r.wall_ms) + ", seed=" + value_text(r.seed) + ")";
}

std::string to_string(const OptimalPath& p) {
    return "OptimalPath(feasible=" + value_text(p.feasible) + ", length=" + value_text(p.length) +
           ", points=" + value_text(static_cast<int>(p.points.rows())) +
           ", clearance=" + value_text(p.clearance) +
           ", graph_nodes=" + value_text(p.graph_nodes) +
           ", graph_edges=" + value_text(p.graph_edges) + ")";
}

std::string to_string(const Segment& s) {
    return "Segment(a=" + value_text(s.a) + ", b=" + value_text(s.b) + ")";
}

std::string to_string(const Problem& p) {
    return "Problem(map=" + value_text(p.map.height()) + "x" + value_text(p.map.width()) +
           ", start=" + to_string(p.start) + ", finish=" + to_string(p.finish) +
           ", safety_width_px=" + value_text(p.safety_width) + ")";
}

std::string to_string(const ObstacleMap& map) {
    return "ObstacleMap(" + value_text(map.height()) + " x " + value_text(map.width()) + " px, " +
           value_text(map.resolution()) + " m/px, " +
           std::to_string(map.obstacles().size()) + " obstacles, beyond the edge " +
           (map.edge() == MapEdge::Obstacle ? "obstacle" : "free") + ")";
}

std::string to_string(const Obstacle& o) {
    return "Obstacle(label=" + value_text(o.label) + ", area=" + value_text(o.area) +
           ", centroid=" + value_text(o.centroid) + ")";
}

std::string to_string(const HsvRange& value) { return describe(value); }
std::string to_string(const ColourClass& value) { return describe(value); }
std::string to_string(const SegmentationConfig& value) { return describe(value); }

std::string to_string(const FieldObstacle& o) {
    return "FieldObstacle(kind=" + value_text(o.kind) + ", " +
           std::to_string(o.polygon.size()) + " vertices)";
}

std::string to_string(const FieldSpec& s) {
    return "FieldSpec(name=" + value_text(s.name) + ", " + value_text(s.width) + " x " +
           value_text(s.height) + " m, " + std::to_string(s.obstacles.size()) + " obstacles)";
}

}  // namespace hpso
