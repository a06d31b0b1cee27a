#include "ampc/studies/controllers/exported_cascade.h"

#include <dlfcn.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <system_error>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/controllers/builtin_controllers_internal.h"

extern char** environ;

namespace ampc {

namespace {

// The diagnostics struct of ampc_controller.h in precision Real (the same layout).
template <typename Real>
struct Diagnostics {
  Real theta_ref;
  int qp_status;
  int qp_iterations;
  Real slack;
  int fallback;
  int rho_clamped;
  int steps;
};

// A private temporary folder, removed with everything in it when this goes.
class TempFolder {
 public:
  TempFolder() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "ampc-exported-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw std::system_error(errno, std::generic_category(),
                              "cannot make a temporary folder");
    }
    path_ = pattern;
  }
  ~TempFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

std::string ReadText(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The first `n` lines of `text`, joined by " | ".
std::string FirstLines(const std::string& text, int n) {
  std::istringstream in(text);
  std::string line, out;
  for (int i = 0; i < n && std::getline(in, line);) {
    if (line.empty()) continue;
    out += (out.empty() ? "" : " | ") + line;
    ++i;
  }
  return out;
}

// Runs argv (argv[0] found on PATH) with stdout and stderr to `log`; the exit status
// (127 when it could not start).
int Run(const std::vector<std::string>& argv, const std::filesystem::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0600);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return 127;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 127;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

template <typename F>
F Symbol(void* handle, const char* name, const std::filesystem::path& source) {
  void* p = ::dlsym(handle, name);
  if (p == nullptr) {
    throw InputError(source.string(), "",
                     std::string("the compiled export has no ") + name +
                         " (not a folder `ampc export` wrote)");
  }
  return reinterpret_cast<F>(p);
}

}  // namespace

std::shared_ptr<const ExportedCode> ExportedCode::Load(
    const std::filesystem::path& source) {
  const std::string where = source.string();
  std::error_code ec;
  if (!std::filesystem::is_directory(source, ec)) {
    throw InputError(where, "", "is not a folder (an `ampc export --out` folder)");
  }
  if (!std::filesystem::is_regular_file(source / "ampc_controller.h", ec) ||
      !std::filesystem::is_regular_file(source / "ampc_config.h", ec)) {
    throw InputError(where, "",
                     "holds no exported controller (no ampc_controller.h and "
                     "ampc_config.h: write it with ampc export --out)");
  }
  // The sources, in name order, and their contents (the cache key).
  std::vector<std::filesystem::path> sources;
  for (const auto& entry : std::filesystem::directory_iterator(source)) {
    const std::string ext = entry.path().extension().string();
    if (entry.is_regular_file() && (ext == ".c" || ext == ".h"))
      sources.push_back(entry.path());
  }
  std::sort(sources.begin(), sources.end());
  std::string key = std::filesystem::absolute(source).lexically_normal().string();
  for (const auto& p : sources)
    key += "\n--" + p.filename().string() + "\n" + ReadText(p);

  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const ExportedCode>> loaded;
  const std::lock_guard<std::mutex> lock(mutex);
  if (const auto it = loaded.find(key); it != loaded.end()) return it->second;

  TempFolder temp;
  const std::filesystem::path library = temp.path() / "libampc_exported.so";
  const std::filesystem::path log = temp.path() / "cc.log";
  // -Bsymbolic: the library's own calls bind inside it, whatever else the process
  // defines.
  std::vector<std::string> argv = {"cc",    "-std=c99", "-O2",
                                   "-fPIC", "-shared",  "-Wl,-Bsymbolic"};
  for (const std::string& a :
       {std::string("-I"), source.string(), std::string("-o"), library.string()}) {
    argv.push_back(a);
  }
  int c_files = 0;
  for (const auto& p : sources) {
    if (p.extension() == ".c") {
      argv.push_back(p.string());
      ++c_files;
    }
  }
  if (c_files == 0) throw InputError(where, "", "holds no C source (*.c)");
  argv.push_back("-lm");
  const int status = Run(argv, log);
  if (status == 127) {
    throw InputError(where, "", "cannot run the C compiler cc (is it on PATH?)");
  }
  if (status != 0) {
    throw InputError(where, "",
                     "the exported sources do not compile with cc -std=c99: " +
                         FirstLines(ReadText(log), 3));
  }
  void* handle = ::dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* e = ::dlerror();
    throw InputError(where, "",
                     std::string("the compiled export does not load: ") + (e ? e : "?"));
  }
  std::shared_ptr<ExportedCode> code(new ExportedCode());
  code->handle_ = handle;
  code->init = Symbol<void*>(handle, "ampc_init", source);
  code->reset = Symbol<void*>(handle, "ampc_reset", source);
  code->step = Symbol<void*>(handle, "ampc_step", source);
  code->diagnostics = Symbol<void*>(handle, "ampc_get_diagnostics", source);
  code->controller_ = Symbol<const char* (*)()>(handle, "ampc_controller_name", source)();
  code->real_size_ = Symbol<int (*)()>(handle, "ampc_real_size", source)();
  code->kind_ = Symbol<int (*)()>(handle, "ampc_controller_kind", source)();
  code->ts_ = Symbol<double (*)()>(handle, "ampc_sample_time", source)();
  code->torque_limit_ = Symbol<double (*)()>(handle, "ampc_torque_limit", source)();
  code->state_size_ = Symbol<std::size_t (*)()>(handle, "ampc_controller_size", source)();
  if (code->real_size_ != 4 && code->real_size_ != 8) {
    throw InputError(where, "",
                     "the export's ampc_real has " + std::to_string(code->real_size_) +
                         " bytes (neither float nor double)");
  }
  loaded.emplace(key, code);
  return code;
}

ExportedCode::~ExportedCode() {
  if (handle_ != nullptr) ::dlclose(handle_);
}

ExportedController::ExportedController(std::shared_ptr<const ExportedCode> code)
    : code_(std::move(code)),
      state_((code_->state_size() + sizeof(std::max_align_t) - 1) /
             sizeof(std::max_align_t)) {
  if (code_->real_size() != 4 && code_->real_size() != 8) {
    throw std::invalid_argument(
        "ExportedController: ampc_real is neither float nor double");
  }
  reinterpret_cast<void (*)(void*)>(code_->init)(state_.data());
}

void ExportedController::Reset() {
  reinterpret_cast<void (*)(void*)>(code_->reset)(state_.data());
}

template <typename Real>
CascadeOutput ExportedController::StepAs(const CascadeMeasurement& m) {
  using StepFn = int (*)(void*, const Real*, const Real*, const Real*, Real*);
  using DiagnosticsFn = const Diagnostics<Real>* (*)(const void*);
  const Real measurement[2] = {static_cast<Real>(m.x), static_cast<Real>(m.theta)};
  const Real reference[1] = {static_cast<Real>(m.x_ref)};
  const Real scheduling[1] = {static_cast<Real>(m.rho)};
  Real output[1] = {0};
  reinterpret_cast<StepFn>(code_->step)(state_.data(), measurement, reference, scheduling,
                                        output);
  const Diagnostics<Real>& d =
      *reinterpret_cast<DiagnosticsFn>(code_->diagnostics)(state_.data());
  CascadeOutput out;
  out.torque = static_cast<double>(output[0]);
  out.theta_ref = static_cast<double>(d.theta_ref);
  out.has_qp = d.qp_status != 0;
  if (out.has_qp) {
    out.qp_status = static_cast<QpStatus>(d.qp_status);
    out.qp_iterations = d.qp_iterations;
    out.slack = static_cast<double>(d.slack);
    out.fallback = d.fallback != 0;
  }
  out.rho_clamped = d.rho_clamped != 0;
  return out;
}

CascadeOutput ExportedController::Step(const CascadeMeasurement& m) {
  return code_->real_size() == 8 ? StepAs<double>(m) : StepAs<float>(m);
}

// The row of exported.
ControllerDefinition ExportedCascadeController() {
  ControllerDefinition d;
  d.name = "exported";
  d.label = "Exported C";
  d.description =
      "the C code `ampc export` wrote (exported.source), compiled on the host and run "
      "in the closed loop";
  d.settings.push_back(TextSetting("controller", "", {},
                                   "the toolkit's name of the exported controller "
                                   "(checked against the export)")
                           .MayBeEmpty());
  d.settings.push_back(TextSetting("source", "", {},
                                   "the folder `ampc export --out` wrote (a relative "
                                   "path is taken from the configuration file's folder)")
                           .MayBeEmpty()
                           .FilePath());
  d.build = [](const ControllerSettings& s, const ControllerContext& c) {
    const std::string& source = s.Text("source");
    if (source.empty()) {
      throw InputError("", "exported.source",
                       "is not set (the folder `ampc export --out` wrote)");
    }
    std::shared_ptr<const ExportedCode> code = ExportedCode::Load(source);
    const std::string& name = s.Text("controller");
    if (!name.empty() && name != code->controller()) {
      throw InputError(source, "exported.controller",
                       "is '" + name + "' but the folder holds an export of '" +
                           code->controller() + "'");
    }
    if (std::abs(code->ts() - c.ts) > 1e-12 * c.ts) {
      throw InputError(source, "exported.source",
                       "was exported for a sample time of " + NumberText(code->ts()) +
                           " s, the scenario runs at " + NumberText(c.ts) + " s");
    }
    if (std::abs(code->torque_limit() - c.torque_limit) > 1e-12 * c.torque_limit) {
      throw InputError(source, "exported.source",
                       "was exported for a torque limit of " +
                           NumberText(code->torque_limit()) + " N·m, the scenario has " +
                           NumberText(c.torque_limit) + " N·m");
    }
    return std::unique_ptr<CascadeController>(
        std::make_unique<ExportedController>(std::move(code)));
  };
  return d;
}

}  // namespace ampc
