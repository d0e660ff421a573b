#include "obscura/retrieval/global_descriptors.h"

#include <map>
#include <set>

#include "obscura/io/blob.h"
#include "obscura/features/hloc_h5.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

constexpr std::string_view kKind = "GLOBDESC";
constexpr uint32_t kVersion = 1;

}  // namespace

void GlobalDescriptorSet::check(std::string_view context) const {
  if (static_cast<size_t>(descriptors.rows()) != names.size()) {
    fail("{}: {} names but {} descriptors", context, names.size(), descriptors.rows());
  }
  std::set<std::string> seen;
  for (const std::string& name : names) {
    if (!seen.insert(name).second) fail("{}: image '{}' appears twice", context, name);
  }
  if (!descriptors.allFinite()) fail("{}: a descriptor value is not finite", context);
}

int GlobalDescriptorSet::find(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::string serialize_global_descriptors(const GlobalDescriptorSet& set) {
  set.check("global descriptors to serialize");
  ByteWriter writer;
  writer.string(set.method);
  writer.string(set.source);
  writer.u32(static_cast<uint32_t>(set.names.size()));
  writer.u32(static_cast<uint32_t>(set.dimension()));
  for (const std::string& name : set.names) writer.string(name);
  writer.raw(set.descriptors.data(), sizeof(float) * set.descriptors.size());
  return seal_blob(kKind, kVersion, writer.bytes());
}

GlobalDescriptorSet deserialize_global_descriptors(std::string_view blob, std::string_view context) {
  ByteReader reader(open_blob(blob, kKind, kVersion, context), context);
  GlobalDescriptorSet set;
  set.method = reader.string();
  set.source = reader.string();
  const uint32_t count = reader.u32();
  const uint32_t dim = reader.u32();
  if (count > reader.remaining() / 4) reader.fail_here(fmt::format("{} names cannot fit", count));
  set.names.resize(count);
  for (std::string& name : set.names) name = reader.string();
  if (static_cast<uint64_t>(count) * dim * sizeof(float) != reader.remaining()) {
    reader.fail_here(fmt::format("{} descriptors of {} floats do not match the {} bytes left",
                                 count, dim, reader.remaining()));
  }
  set.descriptors.resize(count, dim);
  reader.raw(set.descriptors.data(), sizeof(float) * set.descriptors.size());
  set.check(context);
  return set;
}

void write_global_descriptors(const std::filesystem::path& file, const GlobalDescriptorSet& set) {
  write_file_atomic(file, serialize_global_descriptors(set));
}

GlobalDescriptorSet read_global_descriptors(const std::filesystem::path& file) {
  return deserialize_global_descriptors(read_file(file), file.string());
}

GlobalDescriptorSet import_hloc_global_descriptors(const std::filesystem::path& file,
                                                   const std::string& method,
                                                   const std::string& source) {
  const std::map<std::string, Eigen::VectorXf> read = read_hloc_global_descriptors(file);
  GlobalDescriptorSet set;
  set.method = method;
  set.source = source;
  set.descriptors.resize(static_cast<Eigen::Index>(read.size()), read.begin()->second.size());
  for (const auto& [name, descriptor] : read) {
    set.descriptors.row(static_cast<Eigen::Index>(set.names.size())) = descriptor.transpose();
    set.names.push_back(name);
  }
  set.check(file.string());
  return set;
}

void export_hloc_global_descriptors(const std::filesystem::path& file, const GlobalDescriptorSet& set) {
  set.check(file.string());
  std::map<std::string, Eigen::VectorXf> out;
  for (size_t i = 0; i < set.names.size(); ++i) {
    out[set.names[i]] = set.descriptors.row(static_cast<Eigen::Index>(i)).transpose();
  }
  write_hloc_global_descriptors(file, out);
}

}  // namespace obscura
