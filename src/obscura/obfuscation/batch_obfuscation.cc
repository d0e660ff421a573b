#include "obscura/obfuscation/batch_obfuscation.h"

#include <map>
#include <mutex>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "obscura/obfuscation/label_directory.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"
#include "obscura/util/parallel.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

// The output name without its extension: inputs that share it share an output file.
std::string output_stem(const std::string& name) {
  fs::path relative(name);
  if (relative.extension() == ".zst") relative.replace_extension();
  return relative.replace_extension().generic_string();
}

void check_distinct_outputs(const std::vector<ImageFile>& inputs, const fs::path& out_dir) {
  std::map<std::string, const ImageFile*> seen;
  for (const ImageFile& input : inputs) {
    const auto [it, inserted] = seen.emplace(output_stem(input.name), &input);
    if (!inserted) {
      fail("inputs {} and {} would both be written to {}.*; rename one of them", it->second->path.string(),
           input.path.string(), (out_dir / it->first).string());
    }
  }
}

void create_folder(const fs::path& dir, std::string_view what) {
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) fail("{} {}: cannot create the folder: {}", what, dir.string(), error.message());
}

std::string failure_message(const ImageFile& input) {
  try {
    throw;
  } catch (const Error& e) {
    return e.what();
  } catch (const cv::Exception& e) {
    return fmt::format("{}: OpenCV error: {}", input.path.string(), e.err);
  } catch (const std::exception& e) {
    return fmt::format("{}: {}", input.path.string(), e.what());
  } catch (...) {
    return fmt::format("{}: unknown error", input.path.string());
  }
}

}  // namespace

void BatchObfuscationOptions::check() const {
  if (jobs < 1) fail("jobs: expected at least 1, got {}", jobs);
}

std::vector<std::string> obfuscate_batch(const Obfuscator& obfuscator, const std::vector<ImageFile>& inputs,
                                         const BatchObfuscationOptions& options, const ObfuscatedImageSink& sink,
                                         const BatchProgress& progress) {
  options.check();
  std::vector<std::string> errors(inputs.size());
  std::mutex progress_mutex;
  size_t done = 0;
  if (progress) progress(0, inputs.size());
  parallel_for(inputs.size(), options.jobs, [&](size_t i) {
    const ImageFile& input = inputs[i];
    try {
      const cv::Mat original = read_image(input.path);
      sink(i, original, obfuscator.apply(original, {options.models_dir, options.seed, input.name}));
    } catch (...) {
      if (!options.keep_going) throw;
      errors[i] = failure_message(input);
    }
    std::lock_guard lock(progress_mutex);
    ++done;
    if (progress) progress(done, inputs.size());
  });
  return errors;
}

void FolderOutputOptions::check() const {
  if (out_dir.empty()) fail("output folder: expected a folder path");
  for (const auto& [dir, what] : {std::pair{out_dir, "output folder"}, std::pair{labels_dir, "label folder"}}) {
    if (!dir.empty() && fs::exists(dir) && !fs::is_directory(dir)) {
      fail("{} {}: exists and is not a folder", what, dir.string());
    }
  }
  if (format != "auto") parse_image_format(format);
  encode.check();
}

void check_folder_outputs(const std::vector<ImageFile>& inputs, const FolderOutputOptions& output) {
  output.check();
  if (inputs.empty()) fail("no input images given");
  check_distinct_outputs(inputs, output.out_dir);
}

fs::path obfuscated_output_path(const fs::path& dir, const std::string& name, ImageFormat format) {
  return dir / (output_stem(name) + std::string(image_format_extension(format)));
}

std::vector<WrittenImage> obfuscate_to_folder(const Obfuscator& obfuscator, const std::vector<ImageFile>& inputs,
                                              const FolderOutputOptions& output, BatchObfuscationOptions options,
                                              const BatchProgress& progress) {
  options.check();
  check_folder_outputs(inputs, output);
  create_folder(output.out_dir, "output folder");
  if (!output.labels_dir.empty()) create_folder(output.labels_dir, "label folder");
  const nlohmann::json record = {{"obscura_version", OBSCURA_VERSION},
                                 {"scheme", obfuscator.scheme().to_json()},
                                 {"scheme_string", obfuscator.scheme().to_string()},
                                 {"seed", options.seed},
                                 {"format", output.format}};
  write_file_atomic(output.out_dir / "obfuscation.json", record.dump(2) + "\n");

  // Parallelism comes from the images; OpenCV's own threads would only compete.
  if (options.jobs > 1) cv::setNumThreads(1);
  options.keep_going = true;
  std::vector<WrittenImage> written(inputs.size());
  const std::vector<std::string> errors = obfuscate_batch(
      obfuscator, inputs, options,
      [&](size_t i, const cv::Mat&, const ObfuscatedImage& result) {
        const ImageFormat format = output.format == "auto" ? auto_image_format(result) : parse_image_format(output.format);
        const std::string bytes = encode_image(result.image, format, output.encode);
        const fs::path target = obfuscated_output_path(output.out_dir, inputs[i].name, format);
        fs::create_directories(target.parent_path());
        write_file_atomic(target, bytes);
        if (!output.labels_dir.empty() && !result.labels.empty()) {
          write_label_png(obfuscated_output_path(output.labels_dir, inputs[i].name, ImageFormat::png), result.labels);
        }
        written[i].bytes = bytes.size();
        written[i].format = format;
        written[i].hidden_share = hidden_share(result);
      },
      progress);
  for (size_t i = 0; i < inputs.size(); ++i) written[i].error = errors[i];
  return written;
}

}  // namespace obscura
