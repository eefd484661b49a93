#include "mlfb/closuredb/database.hpp"

#include <algorithm>
#include <cmath>

#include "mlfb/closures/law.hpp"
#include "mlfb/core/error.hpp"
#include "mlfb/core/hash.hpp"

namespace mlfb::closuredb {

DomainPolicy parse_domain_policy(const std::string& text) {
  if (text == "error") return DomainPolicy::kError;
  if (text == "clamp") return DomainPolicy::kClamp;
  throw InputError(fmt::format("closure domain policy '{}' unknown; valid: error, clamp", text));
}

// ---------------------------------------------------------------------------------------------------
// Closure

Closure::Closure(ClosureRecord record, DomainPolicy policy)
    : record_(std::move(record)), policy_(policy), clamp_stats_(record_.axes.size()) {
  validate(record_);
  if (record_.kind != ClosureKind::kForm) return;
  const auto& registry = closures::LawRegistry::instance();
  if (!registry.contains(record_.law)) return;  // reported by at(): the database still opens
  const closures::ClosureLaw& law = registry.get(record_.law);
  for (const closures::LawInput& in : law.inputs) {
    int slot = -1;
    double value = in.default_value;
    for (size_t k = 0; k < record_.axes.size(); ++k)
      if (record_.axes[k].input == in.name) slot = static_cast<int>(k);
    for (size_t j = 0; j < record_.parameter_names.size(); ++j)
      if (record_.parameter_names[j] == in.name) value = record_.parameters[j];
    if (auto it = record_.fixed.find(in.name); it != record_.fixed.end()) value = it->second;
    MLFB_CHECK(slot >= 0 || !std::isnan(value),
               "closure '{}' v{}: law '{}' input '{}' is neither an axis, a parameter, fixed nor defaulted",
               record_.name, record_.version, record_.law, in.name);
    law_slot_.push_back(slot);
    law_args_.push_back(value);
  }
  for (const Axis& a : record_.axes) {
    const bool known = std::any_of(law.inputs.begin(), law.inputs.end(),
                                   [&](const closures::LawInput& in) { return in.name == a.input; });
    MLFB_CHECK(known, "closure '{}' v{}: axis '{}' feeds input '{}', which law '{}' does not have",
               record_.name, record_.version, a.name, a.input, record_.law);
  }
}

double Closure::at(const std::map<std::string, double>& point) const {
  std::vector<double> x(record_.axes.size());
  for (size_t k = 0; k < record_.axes.size(); ++k) {
    auto it = point.find(record_.axes[k].name);
    if (it == point.end()) {
      std::string names;
      for (const Axis& a : record_.axes) names += (names.empty() ? "" : ", ") + a.name;
      throw InputError(fmt::format("closure '{}' v{}: axis '{}' not given; axes: {}", record_.name,
                                   record_.version, record_.axes[k].name, names));
    }
    x[k] = it->second;
  }
  for (const auto& [key, value] : point) {
    const bool known =
        std::any_of(record_.axes.begin(), record_.axes.end(), [&](const Axis& a) { return a.name == key; });
    if (!known) {
      std::string names;
      for (const Axis& a : record_.axes) names += (names.empty() ? "" : ", ") + a.name;
      throw InputError(fmt::format("closure '{}' v{} has no axis '{}'; axes: {}", record_.name,
                                   record_.version, key, names.empty() ? "(none)" : names));
    }
  }
  return at(std::span<const double>(x));
}

double Closure::at(std::span<const double> point) const {
  MLFB_CHECK(record_.kind != ClosureKind::kParameters,
             "closure '{}' v{} is a parameter set; read its values with parameter(name)", record_.name,
             record_.version);
  MLFB_CHECK(point.size() == record_.axes.size(), "closure '{}' v{}: {} values for {} axes", record_.name,
             record_.version, point.size(), record_.axes.size());
  std::vector<double> x(point.begin(), point.end());
  for (size_t k = 0; k < x.size(); ++k) {
    const Axis& a = record_.axes[k];
    MLFB_CHECK(!std::isnan(x[k]), "closure '{}' v{}: axis '{}' value is NaN", record_.name, record_.version,
               a.name);
    if (x[k] >= a.lo && x[k] <= a.hi) continue;
    if (policy_ == DomainPolicy::kError)
      throw InputError(
          fmt::format("closure '{}' v{}: axis '{}' = {} [{}] is outside the validity domain [{}, {}]",
                      record_.name, record_.version, a.name, x[k], a.unit, a.lo, a.hi));
    {
      std::lock_guard<std::mutex> guard(clamp_mutex_);
      ClampStats& s = clamp_stats_[k];
      s.min_value = s.count == 0 ? x[k] : std::min(s.min_value, x[k]);
      s.max_value = s.count == 0 ? x[k] : std::max(s.max_value, x[k]);
      ++s.count;
    }
    x[k] = std::clamp(x[k], a.lo, a.hi);
  }
  return record_.kind == ClosureKind::kTable ? eval_table(x) : eval_form(x);
}

double Closure::eval_form(std::span<const double> x) const {
  const auto& registry = closures::LawRegistry::instance();
  if (law_slot_.empty() && !registry.contains(record_.law))
    throw InputError(fmt::format("closure '{}' v{} uses law '{}', which is not registered in this program",
                                 record_.name, record_.version, record_.law));
  const closures::ClosureLaw& law = registry.get(record_.law);
  std::vector<double> args = law_args_;
  for (size_t i = 0; i < args.size(); ++i) {
    if (law_slot_[i] >= 0) args[i] = x[static_cast<size_t>(law_slot_[i])];
    const closures::LawInput& in = law.inputs[i];
    MLFB_CHECK(args[i] >= in.lo && args[i] <= in.hi,
               "closure '{}' v{}: law '{}' input '{}' = {} outside its range [{}, {}]", record_.name,
               record_.version, record_.law, in.name, args[i], in.lo, in.hi);
  }
  return law.eval(args);
}

double Closure::eval_table(std::span<const double> x) const {
  // Multilinear interpolation: the value is the sum over the 2^d corners of the cell holding x of the
  // corner value times the product of the 1-d hat weights (exact for functions linear in each axis).
  const size_t d = record_.axes.size();
  std::vector<size_t> cell(d), stride(d);
  std::vector<double> t(d);
  size_t s = 1;
  for (size_t k = d; k-- > 0;) {
    stride[k] = s;
    s *= record_.axes[k].points.size();
  }
  for (size_t k = 0; k < d; ++k) {
    const auto& p = record_.axes[k].points;
    size_t i = static_cast<size_t>(std::upper_bound(p.begin(), p.end(), x[k]) - p.begin());
    i = std::clamp<size_t>(i, 1, p.size() - 1) - 1;
    cell[k] = i;
    t[k] = (x[k] - p[i]) / (p[i + 1] - p[i]);
  }
  double value = 0.0;
  for (size_t corner = 0; corner < (size_t{1} << d); ++corner) {
    double w = 1.0;
    size_t index = 0;
    for (size_t k = 0; k < d; ++k) {
      const bool upper = (corner >> k) & 1U;
      w *= upper ? t[k] : 1.0 - t[k];
      index += (cell[k] + (upper ? 1 : 0)) * stride[k];
    }
    if (w != 0.0) value += w * record_.values[index];
  }
  return value;
}

double Closure::parameter(const std::string& name) const {
  MLFB_CHECK(record_.kind != ClosureKind::kTable, "closure '{}' v{} is a table, it has no parameter '{}'",
             record_.name, record_.version, name);
  return closuredb::parameter(record_, name);
}

std::vector<ClampRecord> Closure::clamps() const {
  std::lock_guard<std::mutex> guard(clamp_mutex_);
  std::vector<ClampRecord> out;
  for (size_t k = 0; k < clamp_stats_.size(); ++k) {
    const ClampStats& s = clamp_stats_[k];
    if (s.count == 0) continue;
    const Axis& a = record_.axes[k];
    out.push_back({record_.name, record_.version, a.name, s.count, s.min_value, s.max_value, a.lo, a.hi});
  }
  return out;
}

// ---------------------------------------------------------------------------------------------------
// Database

Database::Database(const std::filesystem::path& path, DomainPolicy policy) : path_(path) {
  for (ClosureRecord& r : read_records(path)) {
    const std::string name = r.name;
    const int version = r.version;
    closures_[name][version] = std::make_unique<Closure>(std::move(r), policy);
  }
}

const Closure& Database::closure(const std::string& name) const {
  auto it = closures_.find(name);
  if (it == closures_.end()) {
    std::string valid;
    for (const auto& [n, v] : closures_) valid += (valid.empty() ? "" : ", ") + n;
    throw InputError(fmt::format("closure database {} has no closure '{}'; closures: {}", path_.string(),
                                 name, valid.empty() ? "(none)" : valid));
  }
  return *it->second.rbegin()->second;
}

const Closure& Database::closure(const std::string& name, int version) const {
  closure(name);  // unknown name: the message listing the closures
  const auto& versions = closures_.at(name);
  auto it = versions.find(version);
  if (it == versions.end()) {
    std::string valid;
    for (const auto& [v, c] : versions) valid += (valid.empty() ? "" : ", ") + std::to_string(v);
    throw InputError(fmt::format("closure database {}: closure '{}' has no version {}; versions: {}",
                                 path_.string(), name, version, valid));
  }
  return *it->second;
}

std::vector<std::string> Database::names() const {
  std::vector<std::string> out;
  for (const auto& [n, v] : closures_) out.push_back(n);
  return out;
}

std::vector<const Closure*> Database::all() const {
  std::vector<const Closure*> out;
  for (const auto& [n, versions] : closures_)
    for (const auto& [v, c] : versions) out.push_back(c.get());
  return out;
}

std::vector<ClampRecord> Database::clamp_report() const {
  std::vector<ClampRecord> out;
  for (const Closure* c : all())
    for (ClampRecord& r : c->clamps()) out.push_back(std::move(r));
  return out;
}

// ---------------------------------------------------------------------------------------------------
// Writer

Writer::Writer(const std::filesystem::path& db, bool fresh) : path_(db), lock_(db) {
  if (fresh || !std::filesystem::exists(db)) return;
  for (ClosureRecord& r : read_records(db)) {
    auto key = std::make_pair(r.name, r.version);
    records_.emplace(std::move(key), std::move(r));
  }
}

int Writer::newest_version(const std::string& name) const {
  int newest = 0;
  for (const auto& [key, r] : records_)
    if (key.first == name) newest = std::max(newest, key.second);
  return newest;
}

int Writer::put(ClosureRecord r) {
  if (r.version == 0) {
    const int newest = newest_version(r.name);
    r.version = std::max(newest, 1);
    seal(r);
    if (newest > 0) {
      const ClosureRecord& old = records_.at({r.name, newest});
      if (old.content_sha256 != r.content_sha256 || old.lineage_sha256 != r.lineage_sha256) {
        r.version = newest + 1;
      }
    }
  }
  validate(r);
  seal(r);
  const int version = r.version;
  auto key = std::make_pair(r.name, version);
  records_.insert_or_assign(std::move(key), std::move(r));
  return version;
}

void Writer::remove(const std::string& name) {
  MLFB_CHECK(newest_version(name) > 0, "closure database {} has no closure '{}' to remove", path_.string(),
             name);
  std::erase_if(records_, [&](const auto& kv) { return kv.first.first == name; });
}

void Writer::commit() {
  std::vector<ClosureRecord> all;
  for (const auto& [key, r] : records_) all.push_back(r);
  // write_records goes through core's h5::File: a temporary next to the database, fsynced and renamed
  // over it, then the directory fsynced (rundir.hpp), so an interrupted commit leaves the old file.
  write_records(path_, all);
}

// ---------------------------------------------------------------------------------------------------
// verify

std::vector<VerifyIssue> verify_database(const std::filesystem::path& path) {
  std::vector<VerifyIssue> out;
  for (const ClosureRecord& r : read_records(path)) {
    VerifyIssue v;
    v.closure = r.name;
    v.version = r.version;
    const std::string content = sha256_hex(content_text(r));
    const std::string lineage = sha256_hex(lineage_text(r, content));
    v.content_ok = content == r.content_sha256;
    // The lineage hash also covers the content hash; it is reported separately only when the
    // lineage itself changed.
    v.lineage_ok = sha256_hex(lineage_text(r, r.content_sha256)) == r.lineage_sha256;
    if (!v.content_ok)
      v.message = fmt::format("data changed: content hash {} != stored {}", content, r.content_sha256);
    if (!v.lineage_ok)
      v.message += fmt::format("{}lineage changed: lineage hash {} != stored {}",
                               v.message.empty() ? "" : "; ", lineage, r.lineage_sha256);
    if (v.content_ok && v.lineage_ok) v.message = "ok";
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace mlfb::closuredb
