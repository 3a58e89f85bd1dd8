// The controller loop of controller.c in C++: the feedforward owned by a
// class whose destructor frees it, failures as exceptions.
//
//   controller_cpp Z.csv H ORDER > u.csv
#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "flexdae_planar5dof.h"

constexpr std::size_t N = FLEXDAE_PLANAR5DOF_N;
constexpr std::size_t M = FLEXDAE_PLANAR5DOF_M;
using Outputs = std::array<double, M>;

class Feedforward {
  public:
    Feedforward(double h, std::size_t order, const std::array<double, N> &guess, const Outputs &z0) {
        check(flexdae_planar5dof_create(nullptr, h, order, guess.data(), z0.data(), &handle_), "create");
    }
    ~Feedforward() { flexdae_planar5dof_destroy(handle_); }
    Feedforward(const Feedforward &) = delete;
    Feedforward &operator=(const Feedforward &) = delete;

    /// The torque of the next sample.
    Outputs step(const Outputs &z_next) {
        Outputs u{};
        if (flexdae_planar5dof_step(handle_, z_next.data(), u.data(), nullptr, nullptr) != FLEXDAE_OK) {
            char why[256];
            flexdae_planar5dof_last_error(handle_, why, sizeof why);
            throw std::runtime_error(std::string("step: ") + why);
        }
        return u;
    }

  private:
    static void check(FlexdaeStatus status, const char *what) {
        if (status != FLEXDAE_OK) {
            throw std::runtime_error(std::string(what) + ": status " + std::to_string(static_cast<int>(status)));
        }
    }
    FlexdaePlanar5dof *handle_ = nullptr;
};

static std::vector<Outputs> read_reference(const char *path) {
    std::ifstream file(path);
    std::string line;
    std::getline(file, line);  // header t,z1,z2
    std::vector<Outputs> z;
    while (std::getline(file, line)) {
        std::istringstream row(line);
        std::string cell;
        std::getline(row, cell, ',');  // t
        Outputs values{};
        for (auto &v : values) {
            std::getline(row, cell, ',');
            v = std::stod(cell);
        }
        z.push_back(values);
    }
    return z;
}

int main(int argc, char **argv) {
    if (argc != 4) {
        std::fprintf(stderr, "usage: %s Z.csv H ORDER\n", argv[0]);
        return 2;
    }
    try {
        const auto z = read_reference(argv[1]);
        const double h = std::stod(argv[2]);
        Feedforward feedforward(h, std::stoul(argv[3]), {0.0, 0.3, 0.0}, z.at(0));
        for (std::size_t k = 1; k < z.size(); k++) {
            const Outputs u = feedforward.step(z[k]);
            std::printf("%.17g,%.17g,%.17g\n", k * h, u[0], u[1]);
        }
    } catch (const std::exception &e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    }
    return 0;
}
