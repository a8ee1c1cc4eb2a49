#pragma once
// Seed 000's figures for a HUBO run (docs/hubo-runs.md): what a reader looks at to see whether the
// learned parameters settled and how one greedy evaluation episode walked. The pngs go straight into
// `out_dir` (a run's figures/).
#include <filesystem>
#include <string>

namespace gaitlab::host {

// Seed 000's figures for a HUBO run: figures/parameter.png from trials.csv, and posture.png, com.png
// and feet.png from one evaluation trajectory (docs/hubo-runs.md). Returns false with the reason in
// `error` when gnuplot fails or a file is missing/empty/lacks a needed column (name the file and the column);
// writes nothing half-done (render_gnuplot is atomic per png).
bool plot_hubo_figures(const std::filesystem::path& trials_csv, const std::filesystem::path& trajectory_csv,
                       const std::filesystem::path& out_dir, const std::string& title, std::string* error);

}  // namespace gaitlab::host
