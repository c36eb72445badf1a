// Steps shared by the real-dataset importers (docs/method.md §3, D10, D11): running the pickle
// converter over a source tree, finding subject folders, NaN gap filling, rotation-consistency
// checks, building dataset records from real IMU data, the import summary and the frame every
// import runs in (ImportRun). The per-dataset rules live in import_dip.h, import_totalcapture.h,
// import_imuposer.h and import_pt.h.
#pragma once

#include <ATen/core/Tensor.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "body/body_model.h"
#include "io/dataset_file.h"

namespace mp::io {
class NpzReader;
}

namespace mp::data {

// ---- The pickle converter (scripts/convert_pickle.py, docs/formats.md §8.3) ----

struct ConverterCommand {
  std::string python;  // interpreter: $MP_PYTHON, else /usr/bin/python3 (Debian's, with numpy)
  std::string
      script;  // $MP_CONVERTER, else <exe dir>/../scripts/convert_pickle.py, else the source tree's
};

// Resolves the interpreter and the script. `what` ("import dip") starts the kBadInput message
// when either is missing: "import dip: needs /usr/bin/python3 with numpy (apt-get install
// python3-numpy)".
ConverterCommand find_converter(const std::string& what);

// One converted pickle, reported as soon as the converter finished it.
struct ConvertedFile {
  std::string relative;  // path of the pickle relative to the source root
  std::string npz;       // converted arrays (empty when error is set); the callee may delete it
  std::string error;     // why the pickle could not be read ("" = ok)
};

// Converts `files` (relative to `root`, in this order) with one converter process writing into
// `work_dir`, calling `on_file` for each file in order while the converter works on the next.
// An exception from `on_file` stops the converter and propagates. kBadInput with the
// find_converter() message when python3 or numpy is missing.
void convert_pickles(const std::string& what, const std::string& root,
                     const std::vector<std::string>& files, const std::string& work_dir,
                     const std::function<void(const ConvertedFile&)>& on_file);

// One converted source file, as an importer's per-file step sees it.
struct ConvertedSource {
  size_t index;                 // position in the file list
  const std::string& relative;  // path of the pickle relative to the source root
  std::string path;             // root/relative, for messages (errors name the pickle)
  const io::NpzReader& npz;     // its arrays
};

// The loop every import runs over its files: convert_pickles in a private temporary folder, a
// progress bar "import <source>" over the files, and `on_file` for each file in order (the
// progress advances when it returns; its converted npz is deleted then). A pickle the converter
// could not read is kBadInput naming it; an exception from `on_file` stops the import.
void for_each_converted_pickle(const std::string& source, const std::string& root,
                               const std::vector<std::string>& files,
                               const std::function<void(const ConvertedSource&)>& on_file);

// The .pkl files directly in root/folder as "folder/<file>.pkl", sorted by name (the original
// lists them in file-system order, docs/method.md §12.1).
std::vector<std::string> list_pickles(const std::string& root, const std::string& folder);

// A source pickle in a numbered subject folder (DIP-IMU's s_01 … s_10, IMUPoser's P1 … P10).
struct SubjectPickle {
  std::string relative;  // "<folder>/<file>.pkl", relative to the source root
  int subject = 0;       // the folder's number, 1 … 10
};

// How a dataset names its subject folders.
struct SubjectFolders {
  std::string what;     // "import dip": starts the warning about a folder numbered outside 1 … 10
  std::string pattern;  // a folder name, its number as group 1: "s_(\\d+)"
  std::string names;    // "s_01 … s_10", for messages
  std::string missing;  // what follows "<root>: " when no folder matches
  bool by_number;       // sorted by number (P1, P2, …, P10), else by name
};

// The pickles of `root`'s subject folders 1 … 10 (list_pickles of each; folders numbered
// otherwise are warned about and ignored), folder by folder in sorted order. kBadInput
// "<root>: not a folder", "<root>: <missing>" or "<root>: no .pkl files in the <names> folders".
std::vector<SubjectPickle> find_subject_pickles(const std::string& root,
                                                const SubjectFolders& folders);

// A private temporary folder, removed with everything in it on destruction.
class TempFolder {
 public:
  explicit TempFolder(const std::string& label);  // under std::filesystem::temp_directory_path()
  ~TempFolder();
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// The array `key` of a converted pickle as float64, with its shape checked against `dims` (-1 =
// any size; empty = not checked). kBadInput "<source>: <key>: missing; expected keys <expected>,
// found [...]" or
// "<source>: <key>: expected shape [..], found [..]": errors name the original pickle `source`,
// not the temporary npz.
at::Tensor read_source_array(const io::NpzReader& npz, const std::string& source,
                             const std::string& key, const std::vector<int64_t>& dims,
                             const std::string& expected_keys);

// ---- Pure steps ----

// NaN filling of docs/method.md §3.1 along dim 0 (frames), element by element: `passes` times a
// forward step (a NaN element whose previous frame is finite takes that value) then a backward
// step (likewise from the next frame), each step reading the values as they were at its start.
// 4 passes close gaps of up to 8 frames; longer gaps keep NaN in their middle. Any shape [N,...].
at::Tensor fill_nan_gaps(const at::Tensor& values, int passes = 4);

// Rotation consistency (D10, D11): with M(t) = bone(t)ᵀ·sensor(t), the mean angle (rad) between
// M(t) and their mean rotation (sign-aligned quaternion average). Near 0 when the sensor is
// rigidly attached to the bone in the same world frame. bone, sensor [T,3,3].
double rotation_dispersion(const at::Tensor& bone, const at::Tensor& sensor);

// Finite values only and every matrix a rotation (|RᵀR - I| < 1e-2, det > 0)? "" if so, else
// the reason ("NaN in acc", "ori frame 12 slot 3 is not a rotation").
std::string check_real_imu(const at::Tensor& acc, const at::Tensor& ori);

// A dataset record from real data: acc [N,5,3], ori [N,5,3,3], pose [N,24,3,3] local, tran
// [N,3] (undefined = zeros). joints = mean-shape root-at-origin FK (docs/method.md §4.2); contact
// from mean-shape FK joints plus tran (docs/method.md §2.8) at `fps`; present = 1; shape = zeros.
io::SequenceRecord make_real_record(const body::BodyModel& model, const std::string& name,
                                    const at::Tensor& acc, const at::Tensor& ori,
                                    const at::Tensor& pose, const at::Tensor& tran, double fps);

// ---- Summary ----

struct ImportOutput {
  std::string path;
  std::string split;  // "train", "test" or "all"
  int64_t files = 0, sequences = 0, frames = 0;
  double fps = 30;
};

struct ImportSummary {
  std::string source;  // "dip", "totalcapture", "imuposer"
  int64_t files = 0;   // source pickles found
  int64_t sequences = 0, frames = 0;
  std::vector<ImportOutput> outputs;                         // files written, in order
  std::map<std::string, int64_t> skip_counts;                // short reason -> sequences
  std::vector<std::pair<std::string, std::string>> skipped;  // file, full reason
  std::vector<std::string> notes;                            // decisions the user should see
  double seconds = 0;

  void skip(const std::string& file, const std::string& category, const std::string& detail);
};

// Writes the split outputs that received sequences (DatasetWriter: atomic), fills `summary`
// outputs; splits without sequences are not written and get a note. kBadInput if no split
// received a sequence ("<root>: no usable sequences ...; nothing written").
class SplitWriters {
 public:
  SplitWriters(const std::string& root, const io::DatasetAttributes& attributes);
  void add_split(const std::string& split, const std::string& path);
  void append(const std::string& split, const io::SequenceRecord& record);
  void count_file(const std::string& split);
  // Closes (renames) every non-empty output; call once, after all appends.
  void close(ImportSummary& summary);

 private:
  struct Split {
    std::string name, path;
    std::unique_ptr<io::DatasetWriter> writer;
    int64_t files = 0;
  };
  Split& find(const std::string& split);
  std::string root_;
  io::DatasetAttributes attributes_;
  std::vector<Split> splits_;
};

// Attributes shared by the imports: 30 fps, `source`, `has_translation`, sensor set "mobileposer",
// the body model's name ("builtin" or `model_path`) and hash; the caller adjusts the rest.
io::DatasetAttributes import_attributes(const std::string& source, bool has_translation,
                                        const body::BodyModel& model,
                                        const std::string& model_path);

// "<prefix>_<split>.h5"; a trailing ".h5" on the prefix is dropped first.
std::string split_path(const std::string& prefix, const std::string& split);

// ---- The frame of an import ----

// kBadInput "<what>: a source folder (<source_hint>) is required" or "<what>: --out is required".
void require_source_and_out(const std::string& what, const std::string& source_dir,
                            const std::string& source_hint, const std::string& out_prefix);

// (split, path) of each output.
using SplitOutputs = std::vector<std::pair<std::string, std::string>>;
// train and test at split_path(prefix, "train") and split_path(prefix, "test").
SplitOutputs train_test_outputs(const std::string& prefix);

// What every import does around its dataset's own rules, in this order: start the clock, count
// the source files found, load the body model, open the split outputs, convert and handle the
// files, close the outputs into the summary and stop the clock.
class ImportRun {
 public:
  // Starts the clock; `source` ("dip") is the summary's source, messages say "import <source>".
  explicit ImportRun(const std::string& source);
  ImportRun(const ImportRun&) = delete;
  ImportRun& operator=(const ImportRun&) = delete;

  ImportSummary summary;

  // Counts `files` as the source files found (summary.files) and hands them back.
  template <typename File>
  std::vector<File> found(std::vector<File> files) {
    summary.files = static_cast<int64_t>(files.size());
    return files;
  }
  // The body model (`path` empty = the built-in body, logged as "import <source>: no
  // --body-model given: <builtin_note> use the built-in body (not SMPL)").
  std::shared_ptr<const body::BodyModel> load_body(const std::string& path,
                                                   const std::string& builtin_note) const;
  // import_attributes() for this source.
  io::DatasetAttributes attributes(bool has_translation, const body::BodyModel& model,
                                   const std::string& model_path) const;
  // The outputs, as SplitWriters over `root` (which names the source in errors); call once.
  SplitWriters& open_outputs(const std::string& root, const io::DatasetAttributes& attributes,
                             const SplitOutputs& outputs);
  // for_each_converted_pickle over the files' `relative` paths, calling
  // on_file(files[converted.index], converted).
  template <typename File, typename OnFile>
  void for_each_file(const std::string& root, const std::vector<File>& files,
                     const OnFile& on_file) const {
    std::vector<std::string> relative;
    for (const auto& f : files) relative.push_back(f.relative);
    for_each_converted_pickle(source_, root, relative, [&](const ConvertedSource& converted) {
      on_file(files[converted.index], converted);
    });
  }
  // Closes the outputs into the summary (SplitWriters::close) and stops the clock.
  ImportSummary finish();

 private:
  std::string source_;
  std::chrono::steady_clock::time_point started_;
  std::unique_ptr<SplitWriters> writers_;
};

}  // namespace mp::data
