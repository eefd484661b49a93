#include "mlfb/coupler/message.hpp"

#include <bit>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

namespace mlfb::coupler {

static_assert(std::endian::native == std::endian::little, "the wire format assumes a little-endian host");

namespace {

class Writer {
 public:
  explicit Writer(std::vector<std::uint8_t>& out) : out_(out) {}
  template <class T>
  void pod(T v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out_.insert(out_.end(), p, p + sizeof(T));
  }
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    out_.insert(out_.end(), b, b + n);
  }
  void str(const std::string& s) {
    pod(static_cast<std::uint32_t>(s.size()));
    bytes(s.data(), s.size());
  }

 private:
  std::vector<std::uint8_t>& out_;
};

class Reader {
 public:
  Reader(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  void need(std::size_t k, const char* what) const {
    if (n_ - pos_ < k) throw std::runtime_error(fmt::format("message truncated while reading {}", what));
  }
  template <class T>
  T pod(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, d_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string str(const char* what) {
    const auto len = pod<std::uint32_t>(what);
    need(len, what);
    std::string s(reinterpret_cast<const char*>(d_ + pos_), len);
    pos_ += len;
    return s;
  }
  const std::uint8_t* take(std::size_t k, const char* what) {
    need(k, what);
    const std::uint8_t* p = d_ + pos_;
    pos_ += k;
    return p;
  }
  std::size_t left() const { return n_ - pos_; }

 private:
  const std::uint8_t* d_;
  std::size_t n_;
  std::size_t pos_ = 0;
};

std::uint64_t shape_size(const std::vector<std::uint64_t>& shape) {
  std::uint64_t n = 1;
  for (auto s : shape) n *= s;
  return n;
}

}  // namespace

std::vector<std::uint8_t> encode(const Message& m) {
  std::vector<std::uint8_t> out;
  encode(m, out);
  return out;
}

void encode(const Message& m, std::vector<std::uint8_t>& out) {
  out.clear();
  std::size_t payload = 0;
  for (const auto& r : m.records) payload += r.values.size() * sizeof(double) + 64 + r.name.size();
  const std::vector<std::uint8_t> header = Json::to_cbor(m.header);
  out.reserve(16 + header.size() + payload);
  Writer w(out);
  w.bytes("MLFB", 4);
  w.pod(kProtocolVersion);
  w.pod(static_cast<std::uint16_t>(m.type));
  w.pod(static_cast<std::uint32_t>(header.size()));
  w.bytes(header.data(), header.size());
  w.pod(static_cast<std::uint32_t>(m.records.size()));
  for (const auto& r : m.records) {
    if (shape_size(r.shape) != r.values.size())
      throw std::invalid_argument(
          fmt::format("record '{}': {} values do not match its shape", r.name, r.values.size()));
    w.str(r.name);
    w.str(r.units);
    w.pod(static_cast<std::uint8_t>(r.shape.size()));
    for (auto s : r.shape) w.pod(s);
    w.pod(static_cast<std::uint32_t>(r.lineage.size()));
    for (const auto& [k, v] : r.lineage) {
      w.str(k);
      w.str(v);
    }
    w.pod(static_cast<std::uint64_t>(r.values.size()));
    w.bytes(r.values.data(), r.values.size() * sizeof(double));
  }
}

Message decode(const std::uint8_t* data, std::size_t size) {
  Reader r(data, size);
  const std::uint8_t* magic = r.take(4, "magic");
  if (std::memcmp(magic, "MLFB", 4) != 0) throw std::runtime_error("not an mlfb message (bad magic)");
  const auto protocol = r.pod<std::uint16_t>("protocol");
  if (protocol != kProtocolVersion)
    throw std::runtime_error(fmt::format("message protocol {} differs from this program's protocol {}",
                                         protocol, kProtocolVersion));
  Message m;
  m.type = static_cast<MsgType>(r.pod<std::uint16_t>("type"));
  const auto hlen = r.pod<std::uint32_t>("header length");
  const std::uint8_t* h = r.take(hlen, "header");
  m.header = Json::from_cbor(h, h + hlen);
  const auto nrec = r.pod<std::uint32_t>("record count");
  m.records.resize(nrec);
  for (auto& rec : m.records) {
    rec.name = r.str("record name");
    rec.units = r.str("record units");
    const auto rank = r.pod<std::uint8_t>("record rank");
    rec.shape.resize(rank);
    for (auto& s : rec.shape) s = r.pod<std::uint64_t>("record shape");
    const auto nlin = r.pod<std::uint32_t>("lineage count");
    for (std::uint32_t i = 0; i < nlin; ++i) {
      std::string k = r.str("lineage key");
      rec.lineage[k] = r.str("lineage value");
    }
    const auto nval = r.pod<std::uint64_t>("value count");
    if (nval != shape_size(rec.shape))
      throw std::runtime_error(fmt::format("record '{}': value count does not match shape", rec.name));
    if (nval > r.left() / sizeof(double)) throw std::runtime_error("message truncated while reading values");
    const std::uint8_t* v = r.take(nval * sizeof(double), "values");
    rec.values.resize(nval);
    std::memcpy(rec.values.data(), v, nval * sizeof(double));
  }
  if (r.left() != 0) throw std::runtime_error(fmt::format("{} trailing bytes after the message", r.left()));
  return m;
}

std::optional<std::string> check_hello(const Json& hello, const std::string& hub_code_version) {
  const auto protocol = hello.value("protocol", -1);
  const std::string model = hello.value("model", std::string("?"));
  if (protocol != kProtocolVersion)
    return fmt::format("worker '{}' speaks protocol {}, the hub speaks protocol {}", model, protocol,
                       kProtocolVersion);
  const std::string code = hello.value("code_version", std::string());
  if (code != hub_code_version)
    return fmt::format("worker '{}' was built from code version '{}', the hub from '{}'", model, code,
                       hub_code_version);
  return std::nullopt;
}

Json records_to_json(const std::vector<Record>& records) {
  Json out = Json::array();
  for (const auto& r : records) {
    Json j;
    j["name"] = r.name;
    j["units"] = r.units;
    j["shape"] = r.shape;
    j["values"] = r.values;
    j["lineage"] = r.lineage;
    out.push_back(std::move(j));
  }
  return out;
}

std::vector<Record> records_from_json(const Json& j) {
  std::vector<Record> out;
  for (const auto& e : j) {
    Record r;
    r.name = e.at("name").get<std::string>();
    r.units = e.at("units").get<std::string>();
    r.shape = e.at("shape").get<std::vector<std::uint64_t>>();
    r.values = e.at("values").get<std::vector<double>>();
    r.lineage = e.at("lineage").get<std::map<std::string, std::string>>();
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace mlfb::coupler
