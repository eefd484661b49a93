#include "mlfb/coupler/journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "mlfb/core/error.hpp"
#include "mlfb/core/hash.hpp"

namespace mlfb::coupler {

namespace fs = std::filesystem;

namespace {

void fsync_dir(const fs::path& dir) {
  int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

void write_all(int fd, const std::string& s, const fs::path& what) {
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::write(fd, s.data() + done, s.size() - done);
    if (n < 0) throw std::runtime_error(fmt::format("cannot write '{}'", what.string()));
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

Journal::Journal(const fs::path& file) {
  // Cut a torn last record (a kill in the middle of a write) so that appends start on a fresh line.
  std::vector<Json> existing = read(file);
  if (fs::exists(file)) {
    std::string text;
    {
      std::ifstream in(file, std::ios::binary);
      std::ostringstream os;
      os << in.rdbuf();
      text = os.str();
    }
    const auto last_nl = text.rfind('\n');
    const std::size_t keep = last_nl == std::string::npos ? 0 : last_nl + 1;
    if (keep != text.size()) fs::resize_file(file, keep);
  }
  seq_ = existing.empty() ? 0 : existing.back().value("seq", 0L);
  fd_ = ::open(file.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  MLFB_CHECK(fd_ >= 0, "cannot open journal '{}'", file.string());
  fsync_dir(file.parent_path());
}

Journal::~Journal() {
  if (fd_ >= 0) ::close(fd_);
}

void Journal::append(Json record, bool durable) {
  {
    std::lock_guard lock(mutex_);
    Json line;
    line["seq"] = ++seq_;
    for (auto& [k, v] : record.items()) line[k] = std::move(v);
    const std::string text = line.dump() + "\n";
    write_all(fd_, text, "journal");
  }
  // Flushed outside the lock: other threads keep appending (their records are flushed by this fsync
  // or the next one) instead of waiting for the disk.
  if (durable) ::fsync(fd_);
}

void Journal::append_batch(std::vector<Json> records, bool durable) {
  if (records.empty()) return;
  std::unique_lock lock(mutex_);
  std::string text;
  for (auto& record : records) {
    Json line;
    line["seq"] = ++seq_;
    for (auto& [k, v] : record.items()) line[k] = std::move(v);
    text += line.dump() + "\n";
  }
  write_all(fd_, text, "journal");  // one write: a kill leaves at most the last line torn
  lock.unlock();
  if (durable) ::fsync(fd_);
}

std::vector<Json> Journal::read(const fs::path& file) {
  std::vector<Json> out;
  std::ifstream in(file);
  if (!in) return out;
  std::string line;
  while (std::getline(in, line)) {
    if (in.eof()) break;  // no trailing newline: a torn record
    if (line.empty()) continue;
    try {
      out.push_back(Json::parse(line));
    } catch (const std::exception&) {
      break;  // a torn record ends the journal
    }
  }
  return out;
}

namespace {

constexpr char kPackMagic[4] = {'M', 'L', 'F', 'R'};
constexpr std::size_t kPackHead = 4 + 4 + 8;

bool pread_all(int fd, void* out, std::size_t n, std::uint64_t off) {
  auto* p = static_cast<char*>(out);
  while (n > 0) {
    const ssize_t k = ::pread(fd, p, n, static_cast<off_t>(off));
    if (k <= 0) return false;
    p += k;
    n -= static_cast<std::size_t>(k);
    off += static_cast<std::uint64_t>(k);
  }
  return true;
}

}  // namespace

ResultCache::ResultCache(fs::path dir) : dir_(std::move(dir)) {
  fs::create_directories(dir_);
  const fs::path pack = dir_ / "results.pack";
  fd_ = ::open(pack.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  MLFB_CHECK(fd_ >= 0, "cannot open result cache '{}'", pack.string());
  // Index the complete entries; the first incomplete or foreign one ends the pack.
  const auto file_size = static_cast<std::uint64_t>(fs::file_size(pack));
  std::uint64_t off = 0;
  while (off + kPackHead <= file_size) {
    char head[kPackHead];
    if (!pread_all(fd_, head, kPackHead, off) || std::memcmp(head, kPackMagic, 4) != 0) break;
    std::uint32_t key_len = 0;
    std::uint64_t body_len = 0;
    std::memcpy(&key_len, head + 4, 4);
    std::memcpy(&body_len, head + 8, 8);
    if (key_len > 1024 || body_len > file_size || off + kPackHead + key_len + body_len > file_size) break;
    std::string key(key_len, '\0');
    if (!pread_all(fd_, key.data(), key_len, off + kPackHead)) break;
    index_[key] = {off + kPackHead + key_len, body_len};
    off += kPackHead + key_len + body_len;
  }
  end_ = off;
  // Cut a torn entry left by a kill so that the pack ends with complete entries.
  if (end_ < file_size && ::ftruncate(fd_, static_cast<off_t>(end_)) != 0)
    throw std::runtime_error(fmt::format("cannot repair result cache '{}'", pack.string()));
}

ResultCache::~ResultCache() {
  if (fd_ >= 0) ::close(fd_);
}

fs::path ResultCache::legacy_path(const std::string& key) const {
  return dir_ / key.substr(0, 2) / (key + ".cbor");
}

std::size_t ResultCache::size() const {
  std::lock_guard lock(mutex_);
  return index_.size();
}

std::optional<Json> ResultCache::get(const std::string& key) const {
  std::vector<std::uint8_t> bytes;
  {
    std::lock_guard lock(mutex_);
    auto it = index_.find(key);
    if (it != index_.end()) {
      bytes.resize(it->second.second);
      if (!pread_all(fd_, bytes.data(), bytes.size(), it->second.first)) return std::nullopt;
    }
  }
  if (bytes.empty()) {
    std::ifstream in(legacy_path(key), std::ios::binary);
    if (!in) return std::nullopt;
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  try {
    Json j = Json::from_cbor(bytes);
    if (j.value("key", std::string()) != key) return std::nullopt;
    return j;
  } catch (const std::exception&) {
    return std::nullopt;  // unreadable entries are recomputed
  }
}

void ResultCache::put(const std::string& key, const Json& value) {
  put_batch({{key, value}});
}

void ResultCache::put_batch(const std::vector<std::pair<std::string, Json>>& entries) {
  if (entries.empty()) return;
  std::string out;
  std::vector<std::pair<std::string, std::pair<std::uint64_t, std::uint64_t>>> added;
  std::unique_lock lock(mutex_);
  std::uint64_t off = end_;
  for (const auto& [key, value] : entries) {
    const std::vector<std::uint8_t> body = Json::to_cbor(value);
    const auto key_len = static_cast<std::uint32_t>(key.size());
    const auto body_len = static_cast<std::uint64_t>(body.size());
    out.append(kPackMagic, 4);
    out.append(reinterpret_cast<const char*>(&key_len), 4);
    out.append(reinterpret_cast<const char*>(&body_len), 8);
    out += key;
    out.append(reinterpret_cast<const char*>(body.data()), body.size());
    added.push_back({key, {off + kPackHead + key_len, body_len}});
    off += kPackHead + key_len + body_len;
  }
  // Written at the end of the last complete entry: a torn entry of a killed run is overwritten.
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::pwrite(fd_, out.data() + done, out.size() - done, static_cast<off_t>(end_ + done));
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(
          fmt::format("cannot write result cache '{}'", (dir_ / "results.pack").string()));
    }
    done += static_cast<std::size_t>(n);
  }
  end_ = off;
  // Flushed outside the lock (get() is not held up by the disk); the entries are indexed, and so
  // served, only once they are on disk.
  lock.unlock();
  if (::fdatasync(fd_) != 0)
    throw std::runtime_error(fmt::format("cannot flush result cache '{}'", (dir_ / "results.pack").string()));
  lock.lock();
  for (auto& [k, loc] : added) index_[k] = loc;
}

std::string canonical_json(const Json& j) {
  switch (j.type()) {
    case Json::value_t::object: {
      std::map<std::string, const Json*> sorted;
      for (const auto& [k, v] : j.items()) sorted[k] = &v;
      std::string s = "{";
      bool first = true;
      for (const auto& [k, v] : sorted) {
        s += (first ? "" : ",") + Json(k).dump() + ":" + canonical_json(*v);
        first = false;
      }
      return s + "}";
    }
    case Json::value_t::array: {
      std::string s = "[";
      for (std::size_t i = 0; i < j.size(); ++i) s += (i ? "," : "") + canonical_json(j[i]);
      return s + "]";
    }
    case Json::value_t::number_float:
      return canonical_double(j.get<double>());
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
      // Integers hash like the same value written as a float (3 and 3.0 are one parameter value).
      return canonical_double(j.get<double>());
    default:
      return j.dump();
  }
}

std::string task_key(const std::string& model, const Json& scene, std::uint64_t seed,
                     const std::string& code_version, const Json& input_hashes) {
  Json k;
  k["model"] = model;
  k["scene"] = scene;
  k["seed"] = std::to_string(seed);
  k["code_version"] = code_version;
  k["inputs"] = input_hashes;
  return sha256_hex(canonical_json(k));
}

}  // namespace mlfb::coupler
