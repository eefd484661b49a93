#pragma once
/// Typed, versioned messages between the campaign hub and model workers. A message is a type, a JSON
/// header (task id, parameters, status) and a list of records (name, units, shape, values, lineage),
/// serialised to a compact binary form:
///   "MLFB" | u16 protocol | u16 type | u32 n | CBOR header (n bytes) | u32 records |
///   per record: str name | str units | u8 rank | u64 dims[rank] | u32 n_lineage | (str key, str value)* |
///               u64 n_values | n_values little-endian IEEE doubles
/// (str = u32 length + UTF-8 bytes). Decoding checks the magic, the protocol and every length.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace mlfb::coupler {

using Json = nlohmann::ordered_json;

/// Version of the wire format and of the hub-worker conversation; bump on any incompatible change.
inline constexpr std::uint16_t kProtocolVersion = 1;

/// Kinds of message.
enum class MsgType : std::uint16_t {
  kHello = 1,     ///< worker -> hub: protocol, code version, model name
  kWelcome = 2,   ///< hub -> worker: accepted
  kRefuse = 3,    ///< hub -> worker: refused, header "reason"
  kTask = 4,      ///< hub -> worker: one task
  kResult = 5,    ///< worker -> hub: outcome of a task
  kProgress = 6,  ///< worker -> hub: fraction done of the current task
  kStop = 7,      ///< hub -> worker: leave the loop
  kEcho = 8,      ///< benchmark: decoded, re-encoded and sent back
  kRawEcho = 9,   ///< benchmark: raw bytes sent back without decoding (plain MPI baseline)
};

/// One named array with its units, shape (row-major) and lineage (where it came from).
struct Record {
  std::string name;
  std::string units;
  std::vector<std::uint64_t> shape;  ///< empty = scalar (one value)
  std::vector<double> values;
  std::map<std::string, std::string> lineage;

  bool operator==(const Record&) const = default;
};

/// A message: type, header and records.
struct Message {
  MsgType type = MsgType::kHello;
  Json header = Json::object();
  std::vector<Record> records;
};

/// Serialises a message (protocol kProtocolVersion). Throws std::invalid_argument if a record's
/// value count does not match its shape.
std::vector<std::uint8_t> encode(const Message& m);
/// The same into `out` (cleared first; its capacity is kept, so a reused buffer is not re-allocated).
void encode(const Message& m, std::vector<std::uint8_t>& out);

/// Parses bytes made by encode(); wrong magic, another protocol or truncated data are a
/// std::runtime_error saying which.
Message decode(const std::uint8_t* data, std::size_t size);
inline Message decode(const std::vector<std::uint8_t>& bytes) {
  return decode(bytes.data(), bytes.size());
}

/// Checks a worker's hello against the hub's protocol and code version: the reason for refusing it,
/// naming both versions, or nothing when it is accepted.
std::optional<std::string> check_hello(const Json& hello, const std::string& hub_code_version);

/// Records <-> JSON (for the result cache and results files).
Json records_to_json(const std::vector<Record>& records);
std::vector<Record> records_from_json(const Json& j);

}  // namespace mlfb::coupler
