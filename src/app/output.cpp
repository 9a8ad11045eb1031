// SPDX-License-Identifier: MIT
#include "app/output.hpp"

#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>

namespace vkskin::app {
namespace {

// The temporary file a signal handler removes. Written only while disarmed; the handler may run
// on any thread (Vulkan drivers start their own), hence an atomic rather than a signal mask.
char g_temp_path[PATH_MAX];
std::atomic<bool> g_temp_armed{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void remove_temp_and_reraise(int sig) {
  if (g_temp_armed.load()) unlink(g_temp_path);
  // Default action with the signal still blocked in this handler: it ends the process on return,
  // and the parent sees the signal, not an exit status.
  signal(sig, SIG_DFL);
  raise(sig);
}

std::string quoted(const std::string& path) { return printable(path); }

// "<path>: --out: <problem>": the output path is the file the message is about.
OutputError output_error(const std::string& path, const std::string& problem) {
  return OutputError(quoted(path) + ": --out", problem);
}

std::string errno_text(int e) { return std::strerror(e); }

const char* kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "a special file";
}

bool same_file(const struct stat& a, const struct stat& b) { return a.st_dev == b.st_dev && a.st_ino == b.st_ino; }

// Refuses what --out may not replace and returns the path the output is renamed onto: the path
// itself. A symlink is never written through: when it leads to a regular file (or nowhere), the
// link itself is replaced by the new file and the file it pointed to is left as it was; when it
// leads to anything else (FIFO, device, socket, directory) it is refused. The output may not be
// the same file (device and inode, symlinks followed) as an input or as this process's standard
// streams: `--out` through /proc/self/fd/1 is refused whatever stdout is.
std::string resolve_target(const std::string& path, const std::vector<io::SourceFile>& inputs) {
  if (path.empty()) throw OutputError("command line: --out", "the file name is empty");
  if (path.back() == '/') throw output_error(path, "names a folder, not a regular file");
  struct stat l {};
  if (lstat(path.c_str(), &l) != 0) {
    if (errno != ENOENT) throw output_error(path, "cannot inspect the output path: " + errno_text(errno));
    return path;  // a new file (a missing folder fails when the temporary file is created)
  }
  struct stat t = l;
  if (S_ISLNK(l.st_mode)) {
    if (stat(path.c_str(), &t) != 0) return path;  // a dangling link: replaced, nothing is followed
    if (!S_ISREG(t.st_mode)) {
      throw output_error(path, std::string("is a symlink to ") + kind_of(t.st_mode) + ", not to a regular file");
    }
  } else if (!S_ISREG(l.st_mode)) {
    throw output_error(path, std::string("is ") + kind_of(l.st_mode) + ", not a regular file");
  }
  for (const io::SourceFile& input : inputs) {
    if (uint64_t(t.st_dev) == input.device && uint64_t(t.st_ino) == input.inode) {
      throw output_error(path, "is the input file " + quoted(input.path) + " (it would be overwritten)");
    }
  }
  static const char* const kStreams[] = {"stdin", "stdout", "stderr"};
  for (int fd = 0; fd <= 2; ++fd) {
    struct stat s {};
    if (fstat(fd, &s) == 0 && same_file(s, t)) {
      throw output_error(path, std::string("is this process's ") + kStreams[fd]);
    }
  }
  return path;
}

// The command-line inputs that exist, as identities taken now.
std::vector<io::SourceFile> identify_inputs(const std::vector<std::string>& paths) {
  std::vector<io::SourceFile> out;
  for (const std::string& input : paths) {
    if (input.empty()) continue;
    if (std::optional<io::SourceFile> source = io::identify_file(input)) out.push_back(std::move(*source));
  }
  return out;
}

// Hidden, short and unique per process: ".vkskin-<FNV-1a of the name>-<pid>.tmp" stays far below
// NAME_MAX whatever the length of the output's own name.
std::string temp_name(const std::string& target, unsigned attempt) {
  const size_t slash = target.rfind('/');
  const std::string dir = slash == std::string::npos ? std::string() : target.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? target : target.substr(slash + 1);
  uint64_t hash = 1469598103934665603ull;
  for (unsigned char c : name) hash = (hash ^ c) * 1099511628211ull;
  char buf[80];
  std::snprintf(buf, sizeof buf, ".vkskin-%016llx-%ld%s%.0u.tmp", static_cast<unsigned long long>(hash),
                static_cast<long>(getpid()), attempt ? "-" : "", attempt);
  return dir + buf;
}

}  // namespace

void reserve_standard_streams() {
  for (int fd = 0; fd <= 2; ++fd) {
    if (fcntl(fd, F_GETFD) == -1 && errno == EBADF) {
      // The lowest free descriptor: fd itself, since lower ones are open by now.
      if (open("/dev/null", O_RDONLY) < 0) std::_Exit(1);
    }
  }
}

void install_signal_handlers() {
  signal(SIGPIPE, SIG_IGN);
  signal(SIGXFSZ, SIG_IGN);
  struct sigaction action {};
  action.sa_handler = remove_temp_and_reraise;
  sigemptyset(&action.sa_mask);
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) sigaddset(&action.sa_mask, sig);
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
    // A signal ignored by the parent stays ignored (nohup, `cmd &` in a script).
    struct sigaction old {};
    if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    sigaction(sig, &action, nullptr);
  }
}

void check_output_path(const std::string& path, const std::vector<io::SourceFile>& inputs) {
  if (!is_stdout_path(path)) resolve_target(path, inputs);
}

void check_output_path(const std::string& path, const std::vector<std::string>& inputs) {
  check_output_path(path, identify_inputs(inputs));
}

OutputFile::OutputFile(const std::string& path, const std::vector<std::string>& inputs)
    : path_(path), inputs_(identify_inputs(inputs)), stdout_(is_stdout_path(path)) {
  if (stdout_) return;
  target_ = resolve_target(path, inputs_);
  for (unsigned attempt = 0; fd_ < 0; ++attempt) {
    const std::string name = temp_name(target_, attempt);
    if (name.size() >= sizeof g_temp_path) throw output_error(path_, "the path is too long");
    // Armed before the file exists, so no signal between open() and arming can leave it behind;
    // the name carries this process's id, so a signal in between removes nobody else's file.
    std::memcpy(g_temp_path, name.c_str(), name.size() + 1);
    g_temp_armed.store(true);
    fd_ = open(name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0666);
    if (fd_ < 0) {
      const int e = errno;
      g_temp_armed.store(false);
      if (e != EEXIST || attempt >= 100) {
        throw output_error(path_, "cannot create a temporary file in its folder: " + errno_text(e));
      }
    }
    if (fd_ >= 0) temp_ = name;
  }
}

void OutputFile::protect(const std::vector<io::SourceFile>& inputs) {
  if (stdout_) return;
  inputs_.insert(inputs_.end(), inputs.begin(), inputs.end());
  try {
    resolve_target(path_, inputs);
  } catch (...) {
    discard();
    throw;
  }
}

OutputFile::~OutputFile() { discard(); }

void OutputFile::discard() {
  if (temp_.empty()) return;
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
  unlink(temp_.c_str());
  g_temp_armed.store(false);
  temp_.clear();
}

void OutputFile::write(std::string_view bytes) {
  if (stdout_) return write_stdout(bytes);
  if (fd_ < 0) throw output_error(path_, "the output file is closed");
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = n < 0 ? errno : EIO;
      discard();
      throw output_error(path_, "cannot write: " + errno_text(e));
    }
    bytes.remove_prefix(size_t(n));
  }
}

void OutputFile::commit() {
  if (stdout_) return flush_stdout();
  if (fd_ < 0) throw output_error(path_, "the output file is closed");
  const int closed = close(fd_);
  const int close_errno = errno;
  fd_ = -1;
  if (closed != 0) {
    discard();
    throw output_error(path_, "cannot write: " + errno_text(close_errno));
  }
  // The path may have changed while the command ran: check it again just before replacing it.
  std::string target;
  try {
    target = resolve_target(path_, inputs_);
  } catch (...) {
    discard();
    throw;
  }
  if (target != target_) {
    discard();
    throw output_error(path_, "changed while the command ran");
  }
  if (rename(temp_.c_str(), target_.c_str()) != 0) {
    const int e = errno;
    discard();
    throw output_error(path_, "cannot move the output into place: " + errno_text(e));
  }
  g_temp_armed.store(false);
  temp_.clear();
}

void write_stdout(std::string_view bytes) {
  if (bytes.empty()) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), stdout) != bytes.size()) {
    throw OutputError("stdout", "write: " + errno_text(errno));
  }
}

void write_report(std::FILE* report, std::string_view text) {
  if (report == stdout) return write_stdout(text);
  std::fwrite(text.data(), 1, text.size(), report);
}

void flush_stdout() {
  if (std::fflush(stdout) != 0) throw OutputError("stdout", "write: " + errno_text(errno));
  if (std::ferror(stdout)) throw OutputError("stdout", "write: an earlier write failed");
}

void close_stdout() {
  flush_stdout();
  if (std::fclose(stdout) != 0) throw OutputError("stdout", "write: " + errno_text(errno));
}

}  // namespace vkskin::app
