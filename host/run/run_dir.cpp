#include "host/run/run_dir.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <sys/wait.h>

namespace gaitlab::host {

namespace fs = std::filesystem;

namespace {

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string() + ": " + std::strerror(errno));
  return std::string(std::istreambuf_iterator<char>(in), {});
}

nlohmann::json parse_file(const fs::path& path) {
  const std::string text = read_file(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(path.string() + " is not valid JSON: " + e.what());
  }
}

}  // namespace

void atomic_write(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + tmp.string() + ": " + std::strerror(errno));
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      throw std::runtime_error("cannot write " + tmp.string() + ": " + std::strerror(err));
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    throw std::runtime_error("cannot flush " + tmp.string() + ": " + std::strerror(errno));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
}

std::string make_run_id(const std::string& task, const std::string& learner, uint64_t seed) {
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  const auto secs = std::chrono::duration_cast<std::chrono::seconds>(now).count();
  return task + "__" + learner + "__" + std::to_string(seed) + "__" + std::to_string(secs);
}

RunDir::RunDir(fs::path dir) : dir_(std::move(dir)) {
  fs::create_directories(dir_ / "checkpoints");
  log_.open(log_path(), std::ios::app);
  if (!log_) throw std::runtime_error("cannot open " + log_path().string() + ": " + std::strerror(errno));
}

RunDir RunDir::create(const fs::path& root, const std::string& id) {
  const fs::path dir = root / id;
  if (fs::exists(dir)) throw std::runtime_error("run directory " + dir.string() + " already exists");
  fs::create_directories(dir);
  return RunDir(dir);
}

RunDir RunDir::open(const fs::path& dir) {
  if (!fs::is_regular_file(dir / "config.json")) {
    throw std::runtime_error(dir.string() + " is not a run directory (no config.json)");
  }
  return RunDir(dir);
}

void RunDir::write_config(const nlohmann::json& config) const {
  atomic_write(dir_ / "config.json", config.dump(2) + "\n");
}

nlohmann::json RunDir::read_config() const { return parse_file(dir_ / "config.json"); }

void RunDir::append_log(const nlohmann::json& line) {
  log_ << line.dump() << '\n';
  log_.flush();
}

void RunDir::write_checkpoint(const nlohmann::json& state) const {
  atomic_write(checkpoint_path(), state.dump() + "\n");
}

std::optional<nlohmann::json> RunDir::read_checkpoint() const {
  if (!fs::exists(checkpoint_path())) return std::nullopt;
  return parse_file(checkpoint_path());
}

void RunDir::write_policy(const nlohmann::json& policy) const {
  atomic_write(policy_path(), policy.dump(2) + "\n");
}

std::vector<nlohmann::json> RunDir::read_log() const {
  std::vector<nlohmann::json> lines;
  std::ifstream in(log_path());
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      lines.push_back(nlohmann::json::parse(line));
    } catch (const nlohmann::json::parse_error&) {
      // A kill mid-append can tear only the last line; everything before it is intact.
    }
  }
  return lines;
}

bool plot_curve(const fs::path& log_jsonl, const fs::path& png, const std::string& title,
                std::string* error) {
  // gnuplot reads a plain table; the jsonl log stays the one source of truth.
  const fs::path table = png.string() + ".dat";
  {
    std::ifstream in(log_jsonl);
    std::ofstream out(table);
    std::string line;
    while (std::getline(in, line)) {
      try {
        const auto j = nlohmann::json::parse(line);
        out << j.value("episode", 0) << ' ' << j.value("reward_window", 0.0) << ' '
            << j.value("episode_return", 0.0) << '\n';
      } catch (const nlohmann::json::exception&) {
      }
    }
  }
  const std::string plot =
      "set title '" + title + "'\n"
      "set xlabel 'episode'\nset ylabel 'reward window (mean of last rewards)'\n"
      "set y2label 'episode return'\nset y2tics\nset grid\nset key bottom right\n"
      "plot '" + table.string() + "' using 1:2 with lines lw 2 title 'reward window', "
      "'' using 1:3 axes x1y2 with points pt 7 ps 0.4 title 'episode return'\n";
  const bool ok = render_gnuplot(png, plot, error);
  std::error_code ec;
  fs::remove(table, ec);
  return ok;
}

bool render_gnuplot(const fs::path& png, const std::string& commands, std::string* error) {
  const fs::path tmp_png = png.string() + ".tmp.png";
  const std::string script = "set terminal pngcairo size 900,500 noenhanced\n"
                             "set output '" + tmp_png.string() + "'\n" + commands;
  const fs::path script_path = png.string() + ".gp";
  {
    std::ofstream s(script_path);
    s << script;
  }
  const std::string cmd = "gnuplot '" + script_path.string() + "' 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string output;
  if (p) {
    char buf[256];
    while (std::fgets(buf, sizeof buf, p)) output += buf;
  }
  const int status = p ? ::pclose(p) : -1;
  std::error_code ec;
  fs::remove(script_path, ec);
  if (status != 0 || !fs::exists(tmp_png)) {
    fs::remove(tmp_png, ec);
    if (error) *error = "gnuplot failed (is gnuplot installed? tools/install-deps): " + output;
    return false;
  }
  fs::rename(tmp_png, png, ec);
  if (ec) {
    if (error) *error = "cannot rename the plot into " + png.string() + ": " + ec.message();
    return false;
  }
  return true;
}

}  // namespace gaitlab::host
