// SPDX-License-Identifier: MIT
// Output safety (SPEC section 8, docs/formats.md "Output files"): --out writes only regular files, never
// the input, through a temporary file in the same folder that a signal or a failure removes; a
// failed write to stdout or --out is an error.
#pragma once

#include "vkskin/io/asset.hpp"
#include "vkskin/model/error.hpp"

#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace vkskin::app {

// An error of an output (the --out path, stdout): its item names that output, so it is printed as
// `error: PATH: --out: PROBLEM` / `error: stdout: ...`, without the input file in front.
class OutputError : public Error {
 public:
  using Error::Error;
};

// Once at start-up, before anything opens a file: closed descriptors 0-2 get /dev/null opened
// read-only, so no output file can land on descriptor 1 and writes to a closed stdout still fail.
void reserve_standard_streams();
// SIGPIPE and SIGXFSZ ignored (a closed pipe or the file size limit become write errors);
// SIGTERM, SIGINT and SIGHUP remove the current temporary file and then end the process as the
// signal would.
void install_signal_handlers();

// An output file being written. The constructor checks the path and creates the temporary file
// (so a bad --out fails before any work); commit() renames it into place. Until then, and when the
// object is destroyed uncommitted (a failed command), no file exists at `path`. Throws
// vkskin::Error naming the path. The path "-" is stdout (the tools' convention): write() goes to
// stdout and commit() flushes it.
class OutputFile {
 public:
  // `inputs`: files the command reads; the output may not be one of them (same device and inode).
  OutputFile(const std::string& path, const std::vector<std::string>& inputs);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Every file the loaded inputs came from (Asset::sources, Scene::sources): refused now when the
  // output is one of them, and again at commit(). Called once the inputs are loaded, so the files
  // a model or scene names (models, external buffers, images) are protected as well.
  void protect(const std::vector<io::SourceFile>& inputs);

  void write(std::string_view bytes);
  void commit();

 private:
  void discard();
  std::string path_;     // as given, for messages
  std::string target_;   // the path renamed onto (resolve_target)
  std::string temp_;
  std::vector<io::SourceFile> inputs_;
  int fd_ = -1;
  bool stdout_ = false;  // path "-"
};

// The output of OutputFile's path "-".
inline bool is_stdout_path(const std::string& path) { return path == "-"; }

// Checks an output path without creating anything (what the constructor and protect() check).
void check_output_path(const std::string& path, const std::vector<std::string>& inputs);
void check_output_path(const std::string& path, const std::vector<io::SourceFile>& inputs);

// Writes to stdout; a failed write throws vkskin::Error("stdout", ...).
void write_stdout(std::string_view bytes);
// A command's report: to stdout through write_stdout(), or to another stream (stderr, when the
// output file is stdout).
void write_report(std::FILE* report, std::string_view text);
// Flushes stdout and throws when any write to it failed (ferror) or the flush does.
void flush_stdout();
// flush_stdout() then fclose(stdout); the last thing a successful command does.
void close_stdout();

}  // namespace vkskin::app
