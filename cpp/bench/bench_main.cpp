// hpso_bench: standalone benchmarks of the core, no Python involved.
//
//   hpso_bench fitness [--size HxW] [--pgm FILE | --field default|PATH.json] [--resolution M]
//                      [--vertices N] [--width W] [--paths K] [--kind random|straight]
//                      [--repeats R] [--seed S] [--json]
//   hpso_bench field   [--size HxW] [--pgm FILE | --field default|PATH.json] [--resolution M]
//                      [--map walls|noise|rooms|specks] [--obstacles K] [--density P]
//                      [--room S] [--form boundary|centroid] [--repeats R]
//                      [--reference-repeats R] [--seed S] [--json]
//   hpso_bench optimal [--field default|PATH.json] [--resolution M] [--repeats R] [--json]
//   hpso_bench plan    [--image FILE | --field default|PATH.json | --generated K]
//                      [--resolution M] [--method NAME] [--runs R] [--particles M]
//                      [--vertices N] [--iterations E] [--restarts K] [--threads T] [--swarm-threads 0|1|2]
//                      [--compare-swarm-threads] [--history] [--edge-strip S] [--random-restarts] [--time-budget-ms T] [--start X,Y]
//                      [--finish X0,Y0,X1,Y1] [--width W]
//                      [--seed S] [--json]
//
// Maps: --field reads a field description in metres (the JSON of hpso_cpp.fields; "default"
// is the package's default_field.json, looked up at ../data/ beside this binary, as installed
// in hpso_cpp/bin/, else in the source tree) and rasterises it at --resolution m/px (default
// 0.01) exactly as Python's Field.rasterise does; the start, finish and safety width then come
// from the field too, as in api.problem_from_field, unless --start, --finish or --width is
// given. --image (or --pgm) names a binary PGM (P5) or a PNG (when built with libpng), read
// with dark pixels (< 128) as obstacles. plan --generated K plans on K generated maps (map
// seeds S + 1000 ...) with R runs each, start at the bottom centre, finish across the top
// (floor(w / 2) + 1 px inside the map's edge, which is an obstacle). Plans
// run without per-iteration history unless --history is given (history scores every path
// exactly; without it the PSO family skips exact scores that cannot matter). Without
// either, plan runs on the default field and fitness and field on a generated FIRA-like map
// (thin walls scaled to --size). field --map picks the generated map: walls (--obstacles K
// thin walls, the default), noise (each pixel an obstacle with probability --density P,
// default 0.1, like MovingAI's random512-10-0), rooms (a grid of 1 px walls every --room S
// px, default 8, each wall with a door at a random place, like MovingAI's 8room maps) or
// specks (--obstacles K single pixels at random places). field times the potential field,
// the planning context (field and fitness evaluator) and, --reference-repeats times (default
// min(R, 5); 0: never), the reference implementation beside it, and counts the floats in
// which the two differ. Pixel coordinates and widths are in pixels. Times are
// wall-clock per operation; the report gives the median, p90 and max over the repeats.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#ifdef HPSO_BENCH_PNG
#include <png.h>
#endif

#include "hpso/field_spec.hpp"
#include "hpso/fitness.hpp"
#include "hpso/interrupt.hpp"
#include "hpso/memory.hpp"
#include "hpso/optimal.hpp"
#include "hpso/planner.hpp"
#include "hpso/potential_field.hpp"
#include "hpso/random.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct Options {
    std::string command;
    int height = 450, width = 400;
    std::string pgm;
    std::string field;         // --field: "default" or a field JSON path; empty: none
    double resolution = 0.01;  // --resolution: metres per pixel of the field raster
    int vertices = 8;
    double safety_width = 40.0;
    bool safety_width_given = false;  // --width overrides a field's safety width
    bool history = false;  // plan: keep per-iteration statistics (scores every path exactly)
    double edge_strip = 0.0;  // plan --edge-strip: > 0 turns the sides' repulsion on with it
    bool random_restarts = false;  // plan --random-restarts: free_space_restarts off
    double time_budget_ms = 0.0;  // plan: PlannerConfig::time_budget_ms (0: none)
    bool refine = false;          // plan: PlannerConfig::refine (the refinement stage)
    int stall = 0;                // plan: PlannerConfig::stall_iterations (0: run E)
    int candidates = 1;           // plan: PlannerConfig::refine_candidates
    int corridor = 0;             // plan: corridor search cell (PlannerConfig::corridor_seed); 0: off
    double spread = 0.0;          // plan: PlannerConfig::corridor_spread (with --corridor)
    int generated = 0;     // plan: plan on this many generated maps instead of one
    int paths = 3000;
    int repeats = 15;
    int obstacles = 8;
    std::string map_kind = "walls";  // field --map: walls, noise, rooms or specks
    double density = 0.1;            // field --map noise: obstacle probability per pixel
    int room = 8;                    // field --map rooms: the room grid's pitch in px
    int reference_repeats = -1;      // field: reference runs; -1: min(repeats, 5)
    std::string form = "boundary";
    std::uint64_t seed = 1;
    bool json = false;
    bool default_allocator = false;  // --default-allocator: glibc's own trimming (baseline)
    bool poll = false;  // --poll: run under an interrupt scope that never stops (its cost)
    bool check_reachability = true;  // --no-reachability: plans without the check (baseline)
    std::string kind = "random";  // paths: random zigzags or near-straight runs
    // plan
    std::string method = "h-pso";
    int runs = 100;
    int particles = 10, iterations = 300, restarts = 3, threads = 1;
    int swarm_threads = hpso::PlannerConfig{}.swarm_threads;  // plan: PlannerConfig::swarm_threads
    // plan --compare-swarm-threads: every seed planned with swarm_threads 1 and 2 in turn
    // (the order alternating), so that both see the same load on a shared machine
    bool compare_swarm_threads = false;
    double start[2] = {-1, -1};      // default: bottom centre
    double finish[4] = {-1, -1, -1, -1};  // default: the top edge
};

#ifndef HPSO_VERSION
#define HPSO_VERSION "unknown"
#endif

void print_usage(std::ostream& out) {
    out << "usage: hpso_bench fitness|field [--size HxW] [--pgm FILE | --field default|PATH.json]\n"
              << "       [--resolution M] [--vertices N] [--width PX] [--paths K] [--kind random|straight]\n"
              << "       [--obstacles K] [--form boundary|centroid] [--repeats R] [--seed S] [--json]\n"
              << "       hpso_bench optimal [--field default|PATH.json] [--resolution M] [--repeats R]\n"
              << "       hpso_bench plan [--image FILE | --field default|PATH.json | --generated K]\n"
              << "       [--resolution M] [--method NAME] [--runs R] [--particles M] [--vertices N]\n"
              << "       [--iterations E] [--restarts K] [--threads T] [--swarm-threads 0|1|2]\n"
              << "       [--compare-swarm-threads] [--history]\n"
              << "       [--edge-strip S] [--random-restarts]\n"
              << "       [--time-budget-ms T] [--refine] [--candidates C] [--stall K] [--corridor CELL]\n"
              << "       [--spread PX] [--no-reachability]\n"
              << "       [--start X,Y] [--finish X0,Y0,X1,Y1] [--width PX] [--seed S] [--json]\n"
              << "maps: --field reads a field JSON in metres (default: the package's default field) and\n"
              << "       rasterises it at --resolution m/px (default 0.01); its start, finish and safety\n"
              << "       width apply unless --start, --finish or --width is given. plan uses the default\n"
              << "       field when neither --pgm nor --field is given; fitness and field a generated map.\n"
              << "       --default-allocator: leave the C library's allocator as it is, which\n"
              << "         returns freed buffers to the system (the module keeps them for reuse)\n"
              << "       --poll: everything under an interrupt scope whose poll never stops (to\n"
              << "       measure what the interruption points cost)\n"
              << "       hpso_bench --help | --version\n";
}

[[noreturn]] void usage(const std::string& error) {
    std::cerr << "hpso_bench: " << error << "\n";
    print_usage(std::cerr);
    std::exit(2);
}

Options parse(int argc, char** argv) {
    if (argc < 2) usage("missing command");
    Options o;
    o.command = argv[1];
    if (o.command == "--help" || o.command == "-h") {
        std::cout << "hpso_bench " << HPSO_VERSION << ": benchmarks of the H-PSO core\n";
        print_usage(std::cout);
        std::exit(0);
    }
    if (o.command == "--version") {
        std::cout << "hpso_bench " << HPSO_VERSION << "\n";
        std::exit(0);
    }
    if (o.command != "fitness" && o.command != "field" && o.command != "plan" &&
        o.command != "optimal") {
        usage("unknown command " + o.command);
    }
    for (int i = 2; i < argc; ++i) {
        const std::string arg = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc) usage(arg + " needs a value");
            return argv[++i];
        };
        try {
            if (arg == "--size") {
                const std::string v = value();
                const auto x = v.find('x');
                if (x == std::string::npos) usage("--size takes HxW");
                o.height = std::stoi(v.substr(0, x));
                o.width = std::stoi(v.substr(x + 1));
            } else if (arg == "--pgm" || arg == "--image") {
                o.pgm = value();
            } else if (arg == "--time-budget-ms") {
                o.time_budget_ms = std::stod(value());
            } else if (arg == "--history") {
                o.history = true;
            } else if (arg == "--random-restarts") {
                o.random_restarts = true;
            } else if (arg == "--edge-strip") {
                o.edge_strip = std::stod(value());
            } else if (arg == "--refine") {
                o.refine = true;
            } else if (arg == "--candidates") {
                o.candidates = std::stoi(value());
            } else if (arg == "--corridor") {
                o.corridor = std::stoi(value());
            } else if (arg == "--spread") {
                o.spread = std::stod(value());
            } else if (arg == "--stall") {
                o.stall = std::stoi(value());
            } else if (arg == "--generated") {
                o.generated = std::stoi(value());
            } else if (arg == "--field") {
                o.field = value();
            } else if (arg == "--resolution") {
                o.resolution = std::stod(value());
            } else if (arg == "--vertices") {
                o.vertices = std::stoi(value());
            } else if (arg == "--width") {
                o.safety_width = std::stod(value());
                o.safety_width_given = true;
            } else if (arg == "--paths") {
                o.paths = std::stoi(value());
            } else if (arg == "--repeats") {
                o.repeats = std::stoi(value());
            } else if (arg == "--obstacles") {
                o.obstacles = std::stoi(value());
            } else if (arg == "--map") {
                o.map_kind = value();
            } else if (arg == "--density") {
                o.density = std::stod(value());
            } else if (arg == "--room") {
                o.room = std::stoi(value());
            } else if (arg == "--reference-repeats") {
                o.reference_repeats = std::stoi(value());
            } else if (arg == "--form") {
                o.form = value();
            } else if (arg == "--seed") {
                o.seed = std::stoull(value());
            } else if (arg == "--kind") {
                o.kind = value();
            } else if (arg == "--method") {
                o.method = value();
            } else if (arg == "--runs") {
                o.runs = std::stoi(value());
            } else if (arg == "--particles") {
                o.particles = std::stoi(value());
            } else if (arg == "--iterations") {
                o.iterations = std::stoi(value());
            } else if (arg == "--restarts") {
                o.restarts = std::stoi(value());
            } else if (arg == "--threads") {
                o.threads = std::stoi(value());
            } else if (arg == "--swarm-threads") {
                o.swarm_threads = std::stoi(value());
            } else if (arg == "--compare-swarm-threads") {
                o.compare_swarm_threads = true;
            } else if (arg == "--start") {
                const std::string v = value();
                if (std::sscanf(v.c_str(), "%lf,%lf", &o.start[0], &o.start[1]) != 2) {
                    usage("--start takes X,Y");
                }
            } else if (arg == "--finish") {
                const std::string v = value();
                if (std::sscanf(v.c_str(), "%lf,%lf,%lf,%lf", &o.finish[0], &o.finish[1],
                                &o.finish[2], &o.finish[3]) != 4) {
                    usage("--finish takes X0,Y0,X1,Y1");
                }
            } else if (arg == "--no-reachability") {
                o.check_reachability = false;
            } else if (arg == "--default-allocator") {
                o.default_allocator = true;
            } else if (arg == "--poll") {
                o.poll = true;
            } else if (arg == "--json") {
                o.json = true;
            } else {
                usage("unknown option " + arg);
            }
        } catch (const std::logic_error&) {
            usage("bad value for " + arg);
        }
    }
    if (o.height < 1 || o.width < 1 || o.vertices < 2 || o.paths < 1 || o.repeats < 1 ||
        o.obstacles < 0 || (o.form != "boundary" && o.form != "centroid") ||
        (o.kind != "random" && o.kind != "straight") ||
        (o.map_kind != "walls" && o.map_kind != "noise" && o.map_kind != "rooms" &&
         o.map_kind != "specks") ||
        !(o.density >= 0.0 && o.density <= 1.0) || o.room < 2) {
        usage("option out of range");
    }
    if (o.reference_repeats < 0) o.reference_repeats = std::min(o.repeats, 5);
    if (!(o.resolution > 0.0) || !std::isfinite(o.resolution)) usage("--resolution must be > 0");
    if (!o.pgm.empty() && !o.field.empty()) usage("--pgm and --field exclude each other");
    if (o.generated < 0) usage("--generated takes a count >= 0");
    if (o.generated > 0 && (!o.pgm.empty() || !o.field.empty())) {
        usage("--generated excludes --image/--pgm and --field");
    }
    if (o.command == "optimal" && (!o.pgm.empty() || o.generated > 0)) {
        usage("optimal needs a field description (--field), not a bitmap");
    }
    if (o.field.empty() && o.pgm.empty() && o.generated == 0 &&
        (o.command == "plan" || o.command == "optimal")) {
        o.field = "default";
    }
    return o;
}

using Rng = hpso::SplitMix64;

// Thin walls 5 cm x 40-80 cm on a 4 m x 4.5 m field, scaled to the map's size.
hpso::ObstacleMap generated_map(const Options& o) {
    std::vector<std::uint8_t> bitmap(static_cast<std::size_t>(o.height) * o.width, 0);
    Rng rng{o.seed};
    const double sx = o.width / 400.0, sy = o.height / 450.0;
    for (int k = 0; k < o.obstacles; ++k) {
        const bool horizontal = rng.uniform() < 0.7;
        const double length = (40.0 + 40.0 * rng.uniform()) * (horizontal ? sx : sy);
        const double thick = 5.0 * (horizontal ? sy : sx);
        const int w = std::max(1, static_cast<int>(horizontal ? length : thick));
        const int h = std::max(1, static_cast<int>(horizontal ? thick : length));
        const int x0 = static_cast<int>(rng.uniform() * std::max(1, o.width - w));
        const int y0 = static_cast<int>((0.15 + 0.7 * rng.uniform()) * std::max(1, o.height - h));
        for (int y = y0; y < std::min(o.height, y0 + h); ++y) {
            for (int x = x0; x < std::min(o.width, x0 + w); ++x) {
                bitmap[static_cast<std::size_t>(y) * o.width + x] = 1;
            }
        }
    }
    return hpso::ObstacleMap::from_vector(std::move(bitmap), o.height, o.width);
}

// The maps of the field benchmark (--map): see the header comment.
hpso::ObstacleMap bench_map(const Options& o) {
    if (o.map_kind == "walls") return generated_map(o);
    const auto w = static_cast<std::size_t>(o.width);
    std::vector<std::uint8_t> bitmap(static_cast<std::size_t>(o.height) * w, 0);
    Rng rng{o.seed};
    auto pick = [&](int n) { return static_cast<int>(rng.uniform() * n); };
    if (o.map_kind == "noise") {
        for (auto& v : bitmap) v = rng.uniform() < o.density ? 1 : 0;
    } else if (o.map_kind == "specks") {
        for (int k = 0; k < o.obstacles; ++k) {
            bitmap[static_cast<std::size_t>(pick(o.height)) * w + static_cast<std::size_t>(pick(o.width))] = 1;
        }
    } else {  // rooms: walls on every S-th row and column, a door of S / 2 px in each wall
        const int s = o.room;
        for (int y = 0; y < o.height; ++y) {
            for (int x = 0; x < o.width; ++x) {
                if (y % s == 0 || x % s == 0) bitmap[static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x)] = 1;
            }
        }
        const int door = std::max(1, s / 2);
        for (int y = 0; y < o.height; y += s) {
            for (int x = 0; x < o.width; x += s) {
                const int along = 1 + pick(s - door);  // the top wall's door, then the left's
                for (int d = 0; d < door && x + along + d < o.width; ++d) {
                    bitmap[static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x + along + d)] = 0;
                }
                const int down = 1 + pick(s - door);
                for (int d = 0; d < door && y + down + d < o.height; ++d) {
                    bitmap[static_cast<std::size_t>(y + down + d) * w + static_cast<std::size_t>(x)] = 0;
                }
            }
        }
    }
    return hpso::ObstacleMap::from_vector(std::move(bitmap), o.height, o.width);
}

hpso::ObstacleMap pgm_map(const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open " + file);
    std::string magic;
    int width = 0, height = 0, maxval = 0;
    in >> magic;
    auto skip_comments = [&] {
        in >> std::ws;
        while (in.peek() == '#') {
            std::string line;
            std::getline(in, line);
            in >> std::ws;
        }
    };
    skip_comments();
    in >> width;
    skip_comments();
    in >> height;
    skip_comments();
    in >> maxval;
    in.get();
    if (magic != "P5" || width < 1 || height < 1 || maxval < 1 || maxval > 255) {
        throw std::runtime_error(file + ": only 8-bit binary PGM (P5) is supported");
    }
    std::vector<std::uint8_t> bitmap(static_cast<std::size_t>(width) * height);
    in.read(reinterpret_cast<char*>(bitmap.data()), static_cast<std::streamsize>(bitmap.size()));
    if (!in) throw std::runtime_error(file + ": truncated");
    for (auto& v : bitmap) v = v < 128 ? 1 : 0;
    return hpso::ObstacleMap::from_vector(std::move(bitmap), height, width);
}

#ifdef HPSO_BENCH_PNG
// A PNG read as 8-bit grey (libpng's simplified API), dark pixels (< 128) as obstacles.
hpso::ObstacleMap png_map(const std::string& file) {
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&image, file.c_str())) {
        throw std::runtime_error(file + ": " + image.message);
    }
    image.format = PNG_FORMAT_GRAY;
    std::vector<std::uint8_t> bitmap(PNG_IMAGE_SIZE(image));
    if (!png_image_finish_read(&image, nullptr, bitmap.data(), 0, nullptr)) {
        const std::string message = image.message;
        png_image_free(&image);
        throw std::runtime_error(file + ": " + message);
    }
    for (auto& v : bitmap) v = v < 128 ? 1 : 0;
    return hpso::ObstacleMap::from_vector(std::move(bitmap), static_cast<int>(image.height),
                                          static_cast<int>(image.width));
}
#endif

// A PGM, or a PNG when the bench was built with libpng.
hpso::ObstacleMap image_map(const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open " + file);
    char magic[4] = {};
    in.read(magic, 4);
    if (std::memcmp(magic, "\x89PNG", 4) == 0) {
#ifdef HPSO_BENCH_PNG
        return png_map(file);
#else
        throw std::runtime_error(file + ": this hpso_bench was built without libpng; use PGM");
#endif
    }
    return pgm_map(file);
}

// The package's default field JSON: ../data/default_field.json beside this binary (the
// installed layout hpso_cpp/bin/hpso_bench, hpso_cpp/data/), else the source tree's copy.
std::string default_field_json(const char* argv0) {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec || exe.empty()) exe = fs::absolute(argv0, ec);
    const fs::path packaged = exe.parent_path().parent_path() / "data" / "default_field.json";
    if (fs::is_regular_file(packaged, ec)) return packaged.string();
    std::string tried = packaged.string();
#ifdef HPSO_DEFAULT_FIELD_JSON
    if (fs::is_regular_file(HPSO_DEFAULT_FIELD_JSON, ec)) return HPSO_DEFAULT_FIELD_JSON;
    tried += std::string(" or ") + HPSO_DEFAULT_FIELD_JSON;
#endif
    throw std::runtime_error("cannot find the default field JSON (tried " + tried + ")");
}

// `text` as a JSON string literal, quotes included.
std::string json_string(const std::string& text) {
    std::string out = "\"";
    for (const char c : text) {
        if (c == '"' || c == '\\') {
            out += '\\';
            out += c;
        } else if (static_cast<unsigned char>(c) < 0x20) {
            char escaped[8];
            std::snprintf(escaped, sizeof escaped, "\\u%04x", static_cast<unsigned>(c));
            out += escaped;
        } else {
            out += c;
        }
    }
    return out + "\"";
}

struct Stats {
    double median = 0, p90 = 0, max = 0;
};

Stats stats(std::vector<double> samples) {
    std::sort(samples.begin(), samples.end());
    auto at = [&](double q) {
        return samples[std::min(samples.size() - 1, static_cast<std::size_t>(q * static_cast<double>(samples.size())))];
    };
    return {at(0.5), at(0.9), samples.back()};
}

std::string machine() {
    std::ifstream cpu("/proc/cpuinfo");
    std::string line;
    while (std::getline(cpu, line)) {
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    }
    return "unknown";
}

int bench_fitness(const Options& o, const hpso::ObstacleMap& map) {
    const hpso::FitnessEvaluator eval(map, o.safety_width);
    Rng rng{o.seed + 1};
    // Start on the bottom edge, finish on the top edge. Random: interior vertices anywhere
    // (a swarm's first iterations); straight: evenly spaced along a random bottom-to-top
    // line, jittered by 2 % of the width (a converging swarm).
    std::vector<double> paths(static_cast<std::size_t>(o.paths) * o.vertices * 2);
    const double w1 = map.width() - 1.0, h1 = map.height() - 1.0;
    for (int k = 0; k < o.paths; ++k) {
        double* p = paths.data() + static_cast<std::size_t>(k) * o.vertices * 2;
        const double x_start = rng.uniform() * w1, x_end = rng.uniform() * w1;
        for (int i = 0; i < o.vertices; ++i) {
            const double s = static_cast<double>(i) / (o.vertices - 1);
            if (o.kind == "random") {
                p[2 * i] = rng.uniform() * w1;
                p[2 * i + 1] = i == 0 ? h1 : i == o.vertices - 1 ? 0.0 : rng.uniform() * h1;
            } else {
                const double jitter = (i == 0 || i == o.vertices - 1) ? 0.0 : 0.02 * w1;
                p[2 * i] = std::clamp(x_start + s * (x_end - x_start) +
                                          jitter * (2.0 * rng.uniform() - 1.0), 0.0, w1);
                p[2 * i + 1] = h1 * (1.0 - s);
            }
        }
    }
    hpso::FitnessWorkspace ws;
    std::vector<double> per_eval_ns;
    double checksum = 0;
    int free_paths = 0;
    for (int r = 0; r < o.repeats; ++r) {
        const auto t0 = Clock::now();
        for (int k = 0; k < o.paths; ++k) {
            const Eigen::Map<const hpso::PathPoints> path(
                paths.data() + static_cast<std::size_t>(k) * o.vertices * 2, o.vertices, 2);
            const auto result = eval.evaluate(path, ws);
            checksum += result.fitness;
            if (r == 0 && result.collision_free) ++free_paths;
        }
        const auto t1 = Clock::now();
        per_eval_ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / o.paths);
    }
    std::vector<double> batch_ns;
    for (int r = 0; r < o.repeats; ++r) {
        const auto t0 = Clock::now();
        const auto results = eval.evaluate_batch(paths.data(), static_cast<std::size_t>(o.paths),
                                                 o.vertices, 1);
        const auto t1 = Clock::now();
        checksum += results.front().fitness;
        batch_ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / o.paths);
    }
    const Stats s = stats(per_eval_ns), b = stats(batch_ns);
    if (o.json) {
        std::printf(
            "{\"bench\": \"fitness\", \"kind\": \"%s\", \"height\": %d, \"width\": %d, \"vertices\": %d, "
            "\"safety_width\": %g, \"paths\": %d, \"repeats\": %d, \"collision_free_paths\": %d, "
            "\"ns_per_eval\": {\"median\": %.1f, \"p90\": %.1f, \"max\": %.1f}, "
            "\"batch_1_thread_ns_per_eval\": {\"median\": %.1f, \"p90\": %.1f, \"max\": %.1f}, "
            "\"machine\": \"%s\", \"checksum\": %.6g}\n",
            o.kind.c_str(), map.height(), map.width(), o.vertices, o.safety_width, o.paths,
            o.repeats, free_paths, s.median, s.p90, s.max, b.median, b.p90, b.max, machine().c_str(), checksum);
    } else {
        std::printf("fitness (%s paths) on %d x %d px, N = %d, w = %g px, %d paths x %d repeats"
                    " (%d free)\n",
                    o.kind.c_str(), map.height(), map.width(), o.vertices, o.safety_width, o.paths, o.repeats,
                    free_paths);
        std::printf("  evaluate:        median %.0f ns, p90 %.0f ns, max %.0f ns per path\n",
                    s.median, s.p90, s.max);
        std::printf("  batch, 1 thread: median %.0f ns, p90 %.0f ns, max %.0f ns per path\n",
                    b.median, b.p90, b.max);
        std::printf("  machine: %s\n", machine().c_str());
    }
    return 0;
}

// The exact optimum of optimal.hpp on a field description: L* and its cost.
int bench_optimal(const Options& o, const hpso::FieldSpec& spec) {
    std::vector<double> ms;
    hpso::OptimalPath best;
    for (int r = 0; r < o.repeats; ++r) {
        const auto t0 = Clock::now();
        best = hpso::shortest_path(spec, o.resolution);
        ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
    const Stats s = stats(ms);
    if (o.json) {
        std::printf("{\"bench\": \"optimal\", \"field\": %s, \"resolution\": %g, "
                    "\"feasible\": %s, \"length_px\": %.4f, \"graph_nodes\": %d, "
                    "\"graph_edges\": %d, \"repeats\": %d, "
                    "\"ms\": {\"median\": %.4f, \"p90\": %.4f, \"max\": %.4f}, \"machine\": \"%s\"}\n",
                    json_string(spec.name).c_str(), o.resolution, best.feasible ? "true" : "false",
                    best.length, best.graph_nodes, best.graph_edges, o.repeats, s.median, s.p90,
                    s.max, machine().c_str());
    } else {
        std::printf("shortest path with clearance on %s at %g m/px: %s, L* = %.2f px "
                    "(%d nodes, %d edges)\n",
                    spec.name.c_str(), o.resolution, best.feasible ? "feasible" : "infeasible",
                    best.length, best.graph_nodes, best.graph_edges);
        std::printf("  median %.3f ms, p90 %.3f ms, max %.3f ms over %d repeats\n  machine: %s\n",
                    s.median, s.p90, s.max, o.repeats, machine().c_str());
    }
    return 0;
}

// How far a field is from the reference: the repulsion's error |dR| in units of q_R q_L (the
// attraction's magnitude), and the angle between the net directions, over the pixels.
struct FieldError {
    double repulsion_max = 0, repulsion_p99 = 0, angle_max = 0, angle_p99 = 0, angle_mean = 0;
};

FieldError field_error(const hpso::PotentialField& field, const hpso::PotentialField& reference,
                       const hpso::PotentialFieldConfig& config) {
    const double unit = config.q_robot * config.q_line > 0 ? config.q_robot * config.q_line : 1.0;
    std::vector<double> dr, angle;
    const std::size_t n = field.net.data.size() / 2;
    for (std::size_t i = 0; i < n; ++i) {
        const auto& a = field.repulsion.data;
        const auto& b = reference.repulsion.data;
        dr.push_back(std::hypot(double{a[2 * i]} - b[2 * i], double{a[2 * i + 1]} - b[2 * i + 1]) / unit);
        const auto& p = field.net.data;
        const auto& q = reference.net.data;
        const double cross = double{p[2 * i]} * q[2 * i + 1] - double{p[2 * i + 1]} * q[2 * i];
        const double dot = double{p[2 * i]} * q[2 * i] + double{p[2 * i + 1]} * q[2 * i + 1];
        angle.push_back(std::abs(std::atan2(cross, dot)) * 180.0 / 3.14159265358979323846);
    }
    FieldError e;
    if (n == 0) return e;
    const Stats r = stats(dr), a = stats(angle);
    std::sort(dr.begin(), dr.end());
    std::sort(angle.begin(), angle.end());
    e.repulsion_max = r.max;
    e.repulsion_p99 = dr[std::min(n - 1, static_cast<std::size_t>(0.99 * static_cast<double>(n)))];
    e.angle_max = a.max;
    e.angle_p99 = angle[std::min(n - 1, static_cast<std::size_t>(0.99 * static_cast<double>(n)))];
    double sum = 0;
    for (const double v : angle) sum += v;
    e.angle_mean = sum / static_cast<double>(n);
    return e;
}

int bench_field(const Options& o, const hpso::ObstacleMap& map) {
    using hpso::Vec2;
    hpso::PotentialFieldConfig config;
    config.repulsion =
        o.form == "centroid" ? hpso::RepulsionForm::Centroid : hpso::RepulsionForm::Boundary;
    const double w1 = map.width() - 1.0, h1 = map.height() - 1.0;
    const Vec2 start = o.start[0] < 0 ? Vec2(0.5 * w1, h1) : Vec2(o.start[0], o.start[1]);
    const hpso::Segment finish =
        o.finish[0] < 0 ? hpso::Segment{Vec2(0.0, 0.0), Vec2(w1, 0.0)}
                        : hpso::Segment{Vec2(o.finish[0], o.finish[1]), Vec2(o.finish[2], o.finish[3])};
    const hpso::Problem problem{map, hpso::Segment{start, start}, finish, o.safety_width};
    auto ms_since = [](Clock::time_point t0) {
        return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    };
    std::vector<double> ms, exact_ms, context_ms, reference_ms, map_ms;
    double checksum = 0;
    hpso::PotentialField field;
    hpso::PotentialFieldConfig exact_config = config;
    exact_config.exact = true;
    const int exact_repeats = o.reference_repeats > 0 ? std::max(o.reference_repeats, std::min(o.repeats, 5)) : 0;
    // Interleaved, so that the machine's load changes hit every measurement alike.
    for (int r = 0; r < o.repeats; ++r) {
        auto t0 = Clock::now();
        field = hpso::compute_potential_field(map, finish, config);
        ms.push_back(ms_since(t0));
        checksum += field.net.data[field.net.data.size() / 2];
        if (r < exact_repeats) {
            t0 = Clock::now();
            const auto exact = hpso::compute_potential_field(map, finish, exact_config);
            exact_ms.push_back(ms_since(t0));
            checksum += exact.net.data[0];
        }
        t0 = Clock::now();
        const hpso::PlanningContext context(problem, config);
        context_ms.push_back(ms_since(t0));
        checksum += context.field().net.data[0];
        t0 = Clock::now();
        const hpso::ObstacleMap again(map.data(), map.height(), map.width(), map.row_stride(),
                                      map.resolution());
        map_ms.push_back(ms_since(t0));
        checksum += static_cast<double>(again.obstacle_pixels());
    }
    std::size_t differing = 0;
    FieldError error;
    for (int r = 0; r < o.reference_repeats; ++r) {
        const auto t0 = Clock::now();
        const auto reference = hpso::detail::compute_potential_field_reference(map, finish, config);
        reference_ms.push_back(ms_since(t0));
        if (r > 0) continue;
        error = field_error(field, reference, config);
        for (const auto* pair : {&field.attraction, &field.repulsion, &field.net}) {
            const hpso::VectorField& ref = pair == &field.attraction ? reference.attraction
                                           : pair == &field.repulsion ? reference.repulsion
                                                                      : reference.net;
            for (std::size_t i = 0; i < ref.data.size(); ++i) {
                if (std::memcmp(&ref.data[i], &pair->data[i], sizeof(float)) != 0) ++differing;
            }
        }
    }
    const Stats s = stats(ms), c = stats(context_ms), m = stats(map_ms);
    const Stats e = exact_ms.empty() ? Stats{} : stats(exact_ms);
    const Stats ref = reference_ms.empty() ? Stats{} : stats(reference_ms);
    const double pixels = static_cast<double>(map.height()) * map.width();
    const std::string kind = o.pgm.empty() && o.field.empty() ? o.map_kind : "file";
    if (o.json) {
        std::printf(
            "{\"bench\": \"field\", \"map\": \"%s\", \"height\": %d, \"width\": %d, "
            "\"obstacles\": %zu, \"obstacle_pixels\": %lld, \"form\": \"%s\", \"repeats\": %d, "
            "\"field_ms\": {\"median\": %.3f, \"p90\": %.3f, \"max\": %.3f}, "
            "\"exact_repeats\": %d, \"exact_ms\": {\"median\": %.3f, \"p90\": %.3f, \"max\": %.3f}, "
            "\"repulsion_error\": {\"max\": %.3g, \"p99\": %.3g}, "
            "\"net_angle_deg\": {\"max\": %.3g, \"p99\": %.3g, \"mean\": %.3g}, "
            "\"context_ms\": {\"median\": %.3f, \"p90\": %.3f, \"max\": %.3f}, "
            "\"map_analysis_ms\": {\"median\": %.3f, \"p90\": %.3f, \"max\": %.3f}, "
            "\"reference_repeats\": %d, \"reference_ms\": {\"median\": %.3f, \"p90\": %.3f, "
            "\"max\": %.3f}, \"floats_differing_from_reference\": %lld, "
            "\"ns_per_pixel\": %.2f, \"machine\": \"%s\", \"checksum\": %.6g}\n",
            kind.c_str(), map.height(), map.width(), map.obstacles().size(),
            static_cast<long long>(map.obstacle_pixels()), o.form.c_str(), o.repeats, s.median,
            s.p90, s.max, exact_repeats, e.median, e.p90, e.max, error.repulsion_max,
            error.repulsion_p99, error.angle_max, error.angle_p99, error.angle_mean, c.median, c.p90, c.max, m.median, m.p90, m.max, o.reference_repeats,
            ref.median, ref.p90, ref.max,
            o.reference_repeats > 0 ? static_cast<long long>(differing) : -1LL,
            s.median * 1e6 / pixels, machine().c_str(), checksum);
    } else {
        std::printf("potential field (%s) on %d x %d px (%s), %zu obstacles, %d repeats\n",
                    o.form.c_str(), map.height(), map.width(), kind.c_str(),
                    map.obstacles().size(), o.repeats);
        std::printf("  field:        median %.2f ms, p90 %.2f ms, max %.2f ms (%.1f ns/px)\n",
                    s.median, s.p90, s.max, s.median * 1e6 / pixels);
        std::printf("  context:      median %.2f ms, p90 %.2f ms, max %.2f ms "
                    "(field and fitness evaluator)\n", c.median, c.p90, c.max);
        if (exact_repeats > 0) {
            std::printf("  exact:        median %.2f ms, p90 %.2f ms, max %.2f ms over %d runs "
                        "(exact = true)\n", e.median, e.p90, e.max, exact_repeats);
        }
        if (o.reference_repeats > 0) {
            std::printf("  reference:    median %.2f ms, p90 %.2f ms, max %.2f ms over %d runs; "
                        "%zu floats differ\n", ref.median, ref.p90, ref.max, o.reference_repeats,
                        differing);
            std::printf("  error:        repulsion max %.3g, p99 %.3g (units of q_R q_L); net "
                        "direction max %.3g deg, p99 %.3g deg, mean %.3g deg\n",
                        error.repulsion_max, error.repulsion_p99, error.angle_max,
                        error.angle_p99, error.angle_mean);
        }
        std::printf("  map analysis: median %.2f ms, p90 %.2f ms, max %.2f ms "
                    "(components, distance map, row counts)\n", m.median, m.p90, m.max);
        std::printf("  machine: %s\n", machine().c_str());
    }
    return 0;
}

// `field_name`: the field's name when the map comes from --field, else empty.
// One map to plan on, with the label reports give it.
// plan --compare-swarm-threads: each job with one and with two swarm threads, in turn.
int compare_swarm_threads(hpso::PlannerConfig config, hpso::Method method,
                          const std::vector<hpso::PlanJob>& jobs) {
    std::vector<double> ms[2], ratio;
    bool same = true;
    for (std::size_t k = 0; k < jobs.size(); ++k) {
        hpso::PlanResult r[2];
        for (int turn = 0; turn < 2; ++turn) {
            const int which = (static_cast<int>(k) + turn) % 2;  // 0: one thread, 1: two
            config.swarm_threads = which + 1;
            r[which] = hpso::plan(*jobs[k].context, config, method, jobs[k].seed);
            ms[which].push_back(r[which].wall_ms);
        }
        same = same && r[0].path == r[1].path && r[0].evaluations == r[1].evaluations;
        ratio.push_back(r[1].wall_ms / r[0].wall_ms);
    }
    const Stats one = stats(ms[0]), two = stats(ms[1]), rs = stats(ratio);
    std::printf("plan %s, %zu seeds, each with 1 and 2 swarm threads in turn\n",
                hpso::method_name(method), jobs.size());
    std::printf("  1 swarm thread,  ms per plan: median %.3f, p90 %.3f, max %.3f\n", one.median,
                one.p90, one.max);
    std::printf("  2 swarm threads, ms per plan: median %.3f, p90 %.3f, max %.3f\n", two.median,
                two.p90, two.max);
    std::printf("  two / one per seed: median %.3f, p90 %.3f; plans %s\n", rs.median, rs.p90,
                same ? "identical" : "DIFFER");
    std::printf("  machine: %s\n", machine().c_str());
    return same ? 0 : 1;
}

struct PlanMap {
    hpso::ObstacleMap map;
    std::string label;
};

// `optimum_px`: the exact optimum L* of the (single) map when known, else <= 0.
int bench_plan(const Options& o, const std::vector<PlanMap>& maps, double optimum_px = 0.0) {
    using hpso::Vec2;
    const hpso::Method method = hpso::parse_method(o.method);
    hpso::PlannerConfig config;
    config.particles = o.particles;
    config.vertices = o.vertices;
    config.iterations = o.iterations;
    config.max_restarts = o.restarts;
    config.record_history = o.history;
    config.time_budget_ms = o.time_budget_ms;
    config.refine = o.refine;
    config.stall_iterations = o.stall;
    config.swarm_threads = o.swarm_threads;
    config.refine_candidates = o.candidates;
    config.corridor_seed = o.corridor > 0;
    if (o.corridor > 0) config.corridor.cell = o.corridor;
    config.corridor_spread = o.spread;
    config.check_reachability = o.check_reachability;
    config.free_space_restarts = !o.random_restarts;
    hpso::PotentialFieldConfig field_config;
    field_config.edge_repulsion = o.edge_strip > 0.0;
    if (o.edge_strip > 0.0) field_config.edge_strip = o.edge_strip;

    // Every map gets its context (potential field) once; plans then reuse it.
    std::vector<hpso::PlanningContext> contexts;
    std::vector<double> context_ms;
    contexts.reserve(maps.size());
    for (const PlanMap& m : maps) {
        const double w1 = m.map.width() - 1.0, h1 = m.map.height() - 1.0;
        // With the map's edge an obstacle the defaults keep floor(w / 2) + 1 px from it, the
        // nearest rows a robot of width w stands on (as hpso_cpp.problems.make_problem).
        const double inset = m.map.edge() == hpso::MapEdge::Obstacle
                                 ? std::min(std::floor(0.5 * o.safety_width) + 1.0, 0.5 * h1)
                                 : 0.0;
        const Vec2 start =
            o.start[0] < 0 ? Vec2(0.5 * w1, h1 - inset) : Vec2(o.start[0], o.start[1]);
        const hpso::Segment finish = o.finish[0] < 0
                                         ? hpso::Segment{Vec2(inset, inset), Vec2(w1 - inset, inset)}
                                         : hpso::Segment{Vec2(o.finish[0], o.finish[1]),
                                                         Vec2(o.finish[2], o.finish[3])};
        const auto t0 = Clock::now();
        contexts.emplace_back(hpso::Problem{m.map, hpso::Segment{start, start}, finish, o.safety_width},
                              field_config);
        context_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
    std::vector<hpso::PlanJob> jobs;
    for (const auto& context : contexts) {
        for (int k = 0; k < o.runs; ++k) jobs.push_back({&context, o.seed + static_cast<std::uint64_t>(k)});
    }
    if (o.compare_swarm_threads) return compare_swarm_threads(config, method, jobs);
    std::vector<hpso::PlanResult> results;
    const auto t0 = Clock::now();
    if (o.threads > 1) {  // throughput of the C++ thread pool
        results = hpso::plan_batch(jobs, config, method, o.threads);
    } else {
        for (const auto& job : jobs) results.push_back(hpso::plan(*job.context, config, method, job.seed));
    }
    const double total_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

    std::vector<double> ms, first_ms, fitness, free_length, refine_ms, corridor_ms;
    int found = 0, single_attempt = 0, no_way = 0;
    std::int64_t evaluations = 0;
    for (const auto& r : results) {
        ms.push_back(r.wall_ms);
        no_way += r.status == hpso::PlanStatus::NoWay;
        found += r.best.collision_free;
        single_attempt += r.best.collision_free && r.restarts == 0;
        fitness.push_back(r.best.fitness);
        if (r.best.collision_free) free_length.push_back(r.best.length);
        evaluations += r.evaluations;
        if (r.first_free_ms >= 0) first_ms.push_back(r.first_free_ms);
        if (o.refine) refine_ms.push_back(r.refine_ms);
        if (o.corridor > 0) corridor_ms.push_back(r.corridor_ms);
    }
    const Stats rm = refine_ms.empty() ? Stats{-1, -1, -1} : stats(refine_ms);
    const Stats cm = corridor_ms.empty() ? Stats{-1, -1, -1} : stats(corridor_ms);
    // Length over L*: shown only when the map's optimum is known (--field).
    Stats ratio{-1, -1, -1};
    if (optimum_px > 0.0 && !free_length.empty()) {
        std::vector<double> ratios;
        for (double len : free_length) ratios.push_back(len / optimum_px);
        ratio = stats(ratios);
    }
    const Stats lengths = free_length.empty() ? Stats{-1, -1, -1} : stats(free_length);
    const auto plans = static_cast<double>(results.size());
    const Stats s = stats(ms), f = stats(fitness), c = stats(context_ms);
    const Stats ff = first_ms.empty() ? Stats{-1, -1, -1} : stats(first_ms);
    double mean_fitness = 0;
    for (double v : fitness) mean_fitness += v / plans;
    const hpso::ObstacleMap& first = maps.front().map;
    const std::string field = maps.size() == 1 ? maps.front().label
                                               : std::to_string(maps.size()) + " generated fields";
    if (o.json) {
        std::printf(
            "{\"bench\": \"plan\", \"method\": \"%s\", \"field\": %s, \"maps\": %zu, "
            "\"height\": %d, \"width\": %d, \"safety_width\": %g, \"particles\": %d, "
            "\"vertices\": %d, \"iterations\": %d, \"max_restarts\": %d, \"history\": %s, "
            "\"threads\": %d, \"swarm_threads\": %d, \"runs\": %d, \"plans\": %zu, \"seed\": %llu, "
            "\"context_ms\": {\"median\": %.3f, \"max\": %.3f}, "
            "\"ms_per_plan\": {\"median\": %.4f, \"p90\": %.4f, \"max\": %.4f}, "
            "\"throughput_ms_per_plan\": %.4f, "
            "\"first_free_ms\": {\"median\": %.4f, \"p90\": %.4f, \"max\": %.4f}, "
            "\"success_rate\": %.4f, \"first_attempt_success_rate\": %.4f, "
            "\"fitness\": {\"mean\": %.4f, \"median\": %.4f, \"min\": %.4f}, "
            "\"free_length_px\": {\"median\": %.3f, \"p90\": %.3f, \"max\": %.3f}, "
            "\"evaluations_per_plan\": %.1f, \"refine\": %s, \"stall_iterations\": %d, "
            "\"refine_ms\": {\"median\": %.4f, \"max\": %.4f}, \"corridor_cell\": %d, \"corridor_spread\": %g, "
            "\"corridor_ms\": {\"median\": %.4f, \"max\": %.4f}, \"optimum_px\": %.3f, "
            "\"length_over_optimum\": {\"median\": %.5f, \"p90\": %.5f, \"max\": %.5f}, "
            "\"machine\": \"%s\"}\n",
            o.method.c_str(), field.empty() ? "null" : json_string(field).c_str(), maps.size(),
            first.height(), first.width(), o.safety_width, o.particles, o.vertices, o.iterations,
            o.restarts, o.history ? "true" : "false", o.threads, o.swarm_threads, o.runs, results.size(),
            static_cast<unsigned long long>(o.seed), c.median, c.max, s.median, s.p90, s.max,
            total_ms / plans, ff.median, ff.p90, ff.max, found / plans, single_attempt / plans,
            mean_fitness, f.median, *std::min_element(fitness.begin(), fitness.end()),
            lengths.median, lengths.p90, lengths.max, static_cast<double>(evaluations) / plans,
            o.refine ? "true" : "false", o.stall, rm.median, rm.max, o.corridor, o.spread, cm.median, cm.max, optimum_px, ratio.median,
            ratio.p90, ratio.max, machine().c_str());
    } else {
        std::printf("plan %s on %s, %d x %d px, w = %g px, M = %d, N = %d, E = %d, restarts <= %d, "
                    "history %s, %zu plans on %d thread(s), swarm threads %d (context median %.1f ms, once per map)\n",
                    o.method.c_str(), field.empty() ? "a map" : field.c_str(), first.height(),
                    first.width(), o.safety_width, o.particles, o.vertices, o.iterations, o.restarts,
                    o.history ? "on" : "off", results.size(), std::max(1, o.threads), o.swarm_threads, c.median);
        std::printf("  ms per plan:         median %.3f, p90 %.3f, max %.3f (throughput %.3f)\n",
                    s.median, s.p90, s.max, total_ms / plans);
        std::printf("  first free path, ms: median %.3f, p90 %.3f, max %.3f (%zu plans)\n",
                    ff.median, ff.p90, ff.max, first_ms.size());
        std::printf("  success %.1f %% (%.1f %% in the first attempt), fitness mean %.3f, median %.3f;"
                    " %.0f evaluations per plan\n",
                    100.0 * found / plans, 100.0 * single_attempt / plans, mean_fitness, f.median,
                    static_cast<double>(evaluations) / plans);
        if (no_way > 0) {
            std::printf("  no way (the reachability check proved it): %d plans\n", no_way);
        }
        if (o.corridor > 0) {
            std::printf("  corridor search, ms: median %.3f, max %.3f (cell %d px, spread %g px)\n",
                        cm.median, cm.max, o.corridor, o.spread);
        }
        if (o.refine) {
            std::printf("  refinement, ms:      median %.3f, max %.3f\n", rm.median, rm.max);
        }
        if (ratio.median > 0) {
            std::printf("  length / L* (L* = %.2f px): median %.4f, p90 %.4f, max %.4f\n",
                        optimum_px, ratio.median, ratio.p90, ratio.max);
        }
        std::printf("  machine: %s\n", machine().c_str());
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    Options o = parse(argc, argv);
    if (!o.default_allocator) (void)hpso::keep_freed_memory_for_reuse();  // as on import
    std::optional<hpso::InterruptScope> scope;
    if (o.poll) scope.emplace([](const hpso::PlanProgress*) { return false; });
    try {
        if (!o.field.empty()) {
            const hpso::FieldSpec spec = hpso::load_field_spec(
                o.field == "default" ? default_field_json(argv[0]) : o.field);
            // The field's problem supplies whatever --start, --finish and --width left unset
            // (its segments are clipped to the map, so never the "unset" value -1).
            const hpso::Problem problem = hpso::to_problem(spec, o.resolution);
            if (!o.safety_width_given) o.safety_width = problem.safety_width;
            if (o.start[0] < 0) {
                o.start[0] = problem.start.a.x();
                o.start[1] = problem.start.a.y();
            }
            if (o.finish[0] < 0) {
                o.finish[0] = problem.finish.a.x();
                o.finish[1] = problem.finish.a.y();
                o.finish[2] = problem.finish.b.x();
                o.finish[3] = problem.finish.b.y();
            }
            if (o.command == "plan") {
                const hpso::OptimalPath optimum = hpso::shortest_path(spec, o.resolution);
                // L* holds for the field's own safety width only.
                const bool known = optimum.feasible && !o.safety_width_given;
                return bench_plan(o, {PlanMap{problem.map, spec.name}},
                                  known ? optimum.length : 0.0);
            }
            if (o.command == "optimal") return bench_optimal(o, spec);
            return o.command == "fitness" ? bench_fitness(o, problem.map)
                                          : bench_field(o, problem.map);
        }
        if (o.command == "plan" && o.generated > 0) {
            std::vector<PlanMap> maps;
            Options one = o;
            for (int k = 0; k < o.generated; ++k) {
                one.seed = o.seed + 1000 + static_cast<std::uint64_t>(k);  // not the plans' seeds
                maps.push_back({generated_map(one), "generated " + std::to_string(one.seed)});
            }
            return bench_plan(o, maps);
        }
        const hpso::ObstacleMap map = !o.pgm.empty() ? image_map(o.pgm)
                                      : o.command == "field" ? bench_map(o)
                                                             : generated_map(o);
        if (o.command == "plan") return bench_plan(o, {PlanMap{map, o.pgm}});
        return o.command == "fitness" ? bench_fitness(o, map) : bench_field(o, map);
    } catch (const std::exception& e) {
        std::cerr << "hpso_bench: " << e.what() << "\n";
        return 1;
    }
}
