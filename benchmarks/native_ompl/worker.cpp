// Native OMPL on a rivernav grid: OMPL's planners with a C++ validity checker, no Python in the loop.
//
//   worker plan  GRID PLANNER SEED SECONDS [MOTION]   one run; prints one JSON line
//   worker plans GRID PLANNER SECONDS MOTION SEED...  one run per seed, in turn, in this one process (as OMPL's
//                                          Benchmark runs a planner's runs); one JSON line each. Every run
//                                          reseeds OMPL's seed generator and makes its space, problem and
//                                          planner anew, so a seed plans what `plan` plans for it.
//   worker check GRID [MOTION] < queries   validity of points ("p x y") and motions ("s x1 y1 x2 y2"),
//                                          one 0/1 per query line, by the same checker the planners use
//
// GRID is the file benchmarks/native_ompl.py writes (`write_grid`): a text header line
//   rivernav-grid 1 H W RESOLUTION START_X START_Y GOAL_X GOAL_Y
// then H*W bytes, row 0 the north edge, 1 where the cell is free at the problem's clearance (water
// farther than the clearance from land: the kit's `GridMap.blocked(clearance)`, negated). Frame as the
// kit's GridMap: x east, y north in metres from the south-west corner; outside the map counts as land.
// MOTION "sampled" (default): OMPL's DiscreteMotionValidator, a state every 0.1 cell; "exact": every
// cell the segment touches, the kit's rule (rivernav.maps.raster.segment_clear, ported line for line).
//
// Time is CPU seconds of this process (CLOCK_PROCESS_CPUTIME_ID), counted from just before solve().
// The planner's termination condition, which OMPL evaluates once per iteration, also watches for a new
// best solution (published to the problem definition, or reported through the intermediate-solution
// callback), so the cost history is stamped to one iteration.

#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/informedtrees/ABITstar.h>
#include <ompl/geometric/planners/informedtrees/AITstar.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

struct Grid {
    int h = 0, w = 0;
    double resolution = 0, sx = 0, sy = 0, gx = 0, gy = 0;
    std::vector<unsigned char> free;

    double width() const { return w * resolution; }
    double height() const { return h * resolution; }

    // The kit's rule: the cell containing (x, y) is free; outside the map is land.
    // A cell by (row from the south, col); off the grid reads as blocked, as the kit's PaddedGrid.
    bool blocked_at(long south, long col) const {
        if (col < 0 || col >= w || south < 0 || south >= h) return true;
        return free[static_cast<size_t>((h - 1 - south) * static_cast<long>(w) + col)] == 0;
    }

    // raster.segment_clear in cell units: the end points' cells, then both cells beside every grid line
    // crossed, and the diagonal neighbours where the segment passes within 1e-9 cell of a grid corner.
    bool segment_clear(double x1, double y1, double x2, double y2) const {
        const double ax = x1 / resolution, ay = y1 / resolution, bx = x2 / resolution, by = y2 / resolution;
        if (blocked_at(floor_l(ay), floor_l(ax)) || blocked_at(floor_l(by), floor_l(bx))) return false;
        for (int axis = 0; axis < 2; ++axis) {
            const double a0 = axis == 0 ? ax : ay, b0 = axis == 0 ? bx : by;
            const double a1 = axis == 0 ? ay : ax, b1 = axis == 0 ? by : bx;
            for (long line = floor_l(std::min(a0, b0)) + 1; line < floor_l(std::max(a0, b0)) + 1; ++line) {
                const double across = a1 + (line - a0) / (b0 - a0) * (b1 - a1);
                const long cell = floor_l(across);
                if (beside(axis, line, cell)) return false;
                const long nearest = floor_l(across + 0.5);
                if (std::abs(across - nearest) < 1e-9 && beside(axis, line, cell == nearest ? cell - 1 : cell + 1))
                    return false;
            }
        }
        return true;
    }

    bool beside(int axis, long line, long cell) const {
        if (axis == 0) return blocked_at(cell, line - 1) || blocked_at(cell, line);
        return blocked_at(line - 1, cell) || blocked_at(line, cell);
    }

    static long floor_l(double v) { return static_cast<long>(std::floor(v)); }

    bool valid(double x, double y) const {
        if (!(x >= 0.0 && x < width() && y >= 0.0 && y < height())) return false;
        const long col = static_cast<long>(std::floor(x / resolution));
        const long south = static_cast<long>(std::floor(y / resolution));
        if (col < 0 || col >= w || south < 0 || south >= h) return false;
        return free[static_cast<size_t>((h - 1 - south) * static_cast<long>(w) + col)] != 0;
    }
};

Grid read_grid(const std::string &file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open grid file " + file);
    std::string header;
    std::getline(in, header);
    std::istringstream hs(header);
    std::string magic;
    int version = 0;
    Grid g;
    hs >> magic >> version >> g.h >> g.w >> g.resolution >> g.sx >> g.sy >> g.gx >> g.gy;
    if (!hs || magic != "rivernav-grid" || version != 1 || g.h < 2 || g.w < 2 || !(g.resolution > 0))
        throw std::runtime_error("not a rivernav-grid 1 file: " + file);
    g.free.resize(static_cast<size_t>(g.h) * g.w);
    in.read(reinterpret_cast<char *>(g.free.data()), static_cast<std::streamsize>(g.free.size()));
    if (in.gcount() != static_cast<std::streamsize>(g.free.size()))
        throw std::runtime_error("grid file " + file + " is short: expected H*W cell bytes");
    return g;
}

double cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Every cell a motion touches must be free (the kit's exact rule), instead of OMPL's sampled states.
class ExactMotionValidator : public ob::MotionValidator {
public:
    ExactMotionValidator(const ob::SpaceInformationPtr &si, const Grid &g) : ob::MotionValidator(si), g_(g) {}

    bool checkMotion(const ob::State *s1, const ob::State *s2) const override {
        const auto *a = s1->as<ob::RealVectorStateSpace::StateType>();
        const auto *b = s2->as<ob::RealVectorStateSpace::StateType>();
        const bool ok = g_.segment_clear(a->values[0], a->values[1], b->values[0], b->values[1]);
        if (ok) ++valid_;
        else ++invalid_;
        return ok;
    }

    // Planners here call the two-state form; this one reports no valid part of a refused motion.
    bool checkMotion(const ob::State *s1, const ob::State *s2, std::pair<ob::State *, double> &last) const override {
        const bool ok = checkMotion(s1, s2);
        if (!ok) {
            if (last.first) si_->copyState(last.first, s1);
            last.second = 0.0;
        }
        return ok;
    }

private:
    const Grid &g_;
};

ob::SpaceInformationPtr space_for(const Grid &g, const std::string &motion) {
    auto space = std::make_shared<ob::RealVectorStateSpace>(2);
    ob::RealVectorBounds bounds(2);
    bounds.setLow(0, 0.0);
    bounds.setHigh(0, g.width());
    bounds.setLow(1, 0.0);
    bounds.setHigh(1, g.height());
    space->setBounds(bounds);
    auto si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker([&g](const ob::State *s) {
        const auto *r = s->as<ob::RealVectorStateSpace::StateType>();
        return g.valid(r->values[0], r->values[1]);
    });
    // OMPL's resolution is a fraction of the space's maximum extent: 0.1 cell here.
    si->setStateValidityCheckingResolution(0.1 * g.resolution / space->getMaximumExtent());
    if (motion == "exact") si->setMotionValidator(std::make_shared<ExactMotionValidator>(si, g));
    else if (motion != "sampled") throw std::runtime_error("unknown motion check " + motion + "; choose sampled or exact");
    si->setup();
    return si;
}

ob::PlannerPtr make_planner(const std::string &name, const ob::SpaceInformationPtr &si) {
    if (name == "BITstar") return std::make_shared<og::BITstar>(si);
    if (name == "ABITstar") return std::make_shared<og::ABITstar>(si);
    if (name == "AITstar") return std::make_shared<og::AITstar>(si);
    if (name == "InformedRRTstar") return std::make_shared<og::InformedRRTstar>(si);
    throw std::runtime_error("unknown planner " + name + "; choose BITstar, ABITstar, AITstar or InformedRRTstar");
}

void set_xy(ob::State *s, double x, double y) {
    auto *r = s->as<ob::RealVectorStateSpace::StateType>();
    r->values[0] = x;
    r->values[1] = y;
}

std::string json_number(double v) {
    if (!std::isfinite(v)) return "null";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}

int plan(const Grid &g, const std::string &name, unsigned seed, double seconds, const std::string &motion) {
    // Before any sampler of this run exists; OMPL refuses seed 0. Once a run has drawn seeds, OMPL logs that
    // reseeding "will not lead to deterministic sampling": true of RNGs made before it, and this run makes all
    // of its own after it, so the message is silenced here (`plans` checks seed for seed against `plan`).
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    ompl::RNG::setSeed(seed + 1);
    ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
    auto si = space_for(g, motion);
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    ob::ScopedState<> start(si->getStateSpace()), goal(si->getStateSpace());
    set_xy(start.get(), g.sx, g.sy);
    set_xy(goal.get(), g.gx, g.gy);
    pdef->setStartAndGoalStates(start, goal);
    auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
    objective->setCostThreshold(ob::Cost(0.0));  // never satisfied: optimise to the budget
    pdef->setOptimizationObjective(objective);

    const double inf = std::numeric_limits<double>::infinity();
    std::vector<std::pair<double, double>> history;  // (cpu s since solve, best cost m)
    double best = inf;
    double t0 = 0.0;
    auto note = [&](double cost, double t) {
        if (cost < best - 1e-9) {
            best = cost;
            history.emplace_back(t, cost);
        }
    };
    pdef->setIntermediateSolutionCallback(
        [&](const ob::Planner *, const std::vector<const ob::State *> &, const ob::Cost cost) {
            note(cost.value(), cpu_seconds() - t0);
        });
    std::size_t seen = 0;
    auto stop = [&]() {
        const double t = cpu_seconds() - t0;
        const std::size_t n = pdef->getSolutionCount();
        if (n != seen) {
            seen = n;
            for (const auto &sol : pdef->getSolutions())
                if (!sol.approximate_) note(sol.cost_.value(), t);
        }
        return t >= seconds;
    };

    auto planner = make_planner(name, si);
    planner->setProblemDefinition(pdef);
    planner->setup();
    t0 = cpu_seconds();
    const ob::PlannerStatus status = planner->solve(ob::PlannerTerminationCondition(stop));
    const double elapsed = cpu_seconds() - t0;
    stop();  // planners that publish their solution only on return (RRT*)

    const bool exact = pdef->hasExactSolution();
    std::vector<std::pair<double, double>> path;
    double length = inf;
    if (exact) {
        auto *p = pdef->getSolutionPath()->as<og::PathGeometric>();
        length = 0.0;
        for (std::size_t i = 0; i < p->getStateCount(); ++i) {
            const auto *r = p->getState(i)->as<ob::RealVectorStateSpace::StateType>();
            if (i) length += std::hypot(r->values[0] - path.back().first, r->values[1] - path.back().second);
            path.emplace_back(r->values[0], r->values[1]);
        }
        note(length, elapsed);
    }
    std::ostringstream out;
    out << "{\"planner\": \"" << name << "\", \"seed\": " << seed << ", \"seconds\": " << json_number(seconds)
        << ", \"motion\": \"" << motion << "\", \"status\": \"" << status.asString() << "\", \"solved\": " << (exact ? "true" : "false")
        << ", \"ttf\": " << json_number(history.empty() ? inf : history.front().first)
        << ", \"cost\": " << json_number(best) << ", \"length\": " << json_number(length)
        << ", \"elapsed\": " << json_number(elapsed) << ", \"history\": [";
    for (std::size_t i = 0; i < history.size(); ++i)
        out << (i ? ", " : "") << "[" << json_number(history[i].first) << ", " << json_number(history[i].second) << "]";
    out << "], \"path\": [";
    for (std::size_t i = 0; i < path.size(); ++i)
        out << (i ? ", " : "") << "[" << json_number(path[i].first) << ", " << json_number(path[i].second) << "]";
    out << "]}";
    std::cout << out.str() << std::endl;
    return 0;
}

int check(const Grid &g, const std::string &motion) {
    auto si = space_for(g, motion);
    ob::ScopedState<> a(si->getStateSpace()), b(si->getStateSpace());
    std::string line;
    while (std::getline(std::cin, line)) {
        std::istringstream ls(line);
        char kind = 0;
        double x1, y1, x2, y2;
        ls >> kind;
        if (kind == 'p' && ls >> x1 >> y1) {
            set_xy(a.get(), x1, y1);
            std::cout << (si->isValid(a.get()) ? '1' : '0') << '\n';
        } else if (kind == 's' && ls >> x1 >> y1 >> x2 >> y2) {
            set_xy(a.get(), x1, y1);
            set_xy(b.get(), x2, y2);
            // checkMotion assumes a valid first state, as planners only extend from valid ones
            std::cout << (si->isValid(a.get()) && si->checkMotion(a.get(), b.get()) ? '1' : '0') << '\n';
        } else if (!line.empty()) {
            throw std::runtime_error("bad query line (want 'p x y' or 's x1 y1 x2 y2'): " + line);
        }
    }
    return 0;
}

}  // namespace

int main(int argc, char **argv) {
    try {
        const std::string mode = argc > 1 ? argv[1] : "";
        if (mode == "plan" && (argc == 6 || argc == 7))
            return plan(read_grid(argv[2]), argv[3], static_cast<unsigned>(std::stoul(argv[4])), std::stod(argv[5]),
                        argc == 7 ? argv[6] : "sampled");
        if (mode == "plans" && argc >= 7) {
            const Grid g = read_grid(argv[2]);
            for (int i = 6; i < argc; ++i)
                if (const int rc = plan(g, argv[3], static_cast<unsigned>(std::stoul(argv[i])), std::stod(argv[4]), argv[5]))
                    return rc;
            return 0;
        }
        if (mode == "check" && (argc == 3 || argc == 4)) return check(read_grid(argv[2]), argc == 4 ? argv[3] : "sampled");
        std::cerr << "usage: worker plan GRID PLANNER SEED SECONDS [sampled|exact] | worker plans GRID PLANNER SECONDS "
                     "sampled|exact SEED... | worker check GRID [sampled|exact] < queries\n";
        return 2;
    } catch (const std::exception &e) {
        std::cerr << "native OMPL worker: " << e.what() << "\n";
        return 1;
    }
}
