#pragma once
// Every message of the gaitlab link, declared once. docs/protocol.md documents each field; the schema
// strings below are what the schema hash and the per-type CRC seeds are computed from, so changing a
// message's fields without changing its schema string is a bug the round-trip tests catch, and
// changing the string changes the hash that HELLO/CAPABILITIES compare.
#include "common/compat.hpp"
#include "common/wire.hpp"

namespace gaitlab {
namespace proto {

constexpr uint8_t kProtocolVersion = 2;
constexpr uint8_t kMaxPayload = 96;  // bytes; the Mega has 8 KiB of SRAM
constexpr uint8_t kMaxJoints = 8;

enum class MsgType : uint8_t {
  Hello = 1,
  Capabilities = 2,
  Heartbeat = 3,
  JointCommand = 4,
  SensorSample = 5,
  Ack = 6,
  Nack = 7,
  Estop = 8,
  ClearEstop = 9,
  Fault = 10,
  ConfigSet = 11,
  ConfigGet = 12,
  ConfigValue = 13,
};
constexpr uint8_t kMsgTypeCount = 14;  // one past the highest type id

enum class RobotKind : uint8_t { Unknown = 0, Mega = 1, Brat = 2 };
enum class JointKind : uint8_t { StepperSteps = 1, ServoMicros = 2 };
enum class SensorKind : uint8_t { None = 0, Adxl345 = 1, Mpu6050 = 2 };
enum class CommandMode : uint8_t { RelativeSteps = 0, AbsoluteSteps = 1, AbsoluteMicros = 2 };

// The node's state machine (docs/protocol.md, "State machine").
enum class NodeState : uint8_t {
  NoSession = 0,  // powered, waiting for HELLO; motors off
  Ready = 1,      // session up, idle
  Executing = 2,  // a JOINT_COMMAND is moving the joints
  Estopped = 3,   // latched until CLEAR_ESTOP; motors off
  Faulted = 4,    // a fault stopped the motors; a new HELLO or CLEAR_ESTOP recovers
};

enum class Status : uint8_t {
  Ok = 0,
  VersionMismatch = 1,
  SchemaMismatch = 2,
  NoSession = 3,
  BadMode = 4,
  BadJointCount = 5,
  Estopped = 6,
  Clamped = 7,
  UnknownKey = 8,
  BadValue = 9,
  Busy = 10,
  BadPayload = 11,
  UnknownType = 12,
  Faulted = 13,
  InUse = 14,         // another host owns the session (NACK names it in owner_addr/owner_port)
  Unauthorized = 15,  // HELLO's auth does not answer the board's challenge for its shared secret
};

enum class FaultCode : uint8_t {
  None = 0,
  LinkTimeout = 1,       // no valid frame within the heartbeat timeout; motors off
  SensorMissing = 2,     // the accelerometer did not identify itself
  SensorRead = 3,        // a read from the accelerometer failed
  JointLimit = 4,        // a command was clamped to a soft limit (detail = joint mask)
  Tilt = 5,              // the board's own tilt limit tripped (detail = tilt in degrees)
  ControllerSilent = 6,  // a servo controller stopped answering
  RxOverrun = 7,         // the UART lost bytes (detail = count)
  Estop = 8,             // an ESTOP message latched the stop (detail = reason)
};

enum class ConfigKey : uint8_t {
  HeartbeatTimeoutMs = 1,  // 50..300 ms (a bound, so motors stop <= 300 ms after the host falls
                           // silent); every accepted HELLO restores the board's default (250)
  StepRateHz = 2,          // stepper rate limit, steps per second
  HoldCoils = 3,           // 0 = release coils when idle, 1 = hold
  TiltLimitDeg = 4,        // 0 = off, 1..90
};

// --- messages ------------------------------------------------------------------------------------

// Flags of HELLO.
constexpr uint8_t kHelloTakeOver = 0x01;  // replace a live session another host owns
constexpr uint8_t kHelloAuthSize = 8;

struct Hello {
  uint8_t protocol_version;
  uint32_t schema_hash;
  uint32_t nonce;
  uint8_t flags;
  // HMAC-SHA256(secret, challenge || nonce) truncated to 8 bytes, both u32 little-endian, where
  // challenge is the one in the board's last HEARTBEAT; zeros when the host has no secret. Boards
  // without a secret ignore it (docs/protocol.md, "Who drives the robot").
  uint8_t auth[kHelloAuthSize];
};

struct JointSpec {
  JointKind kind;
  int16_t min;  // steps (2048 per output turn) or µs, by kind
  int16_t max;
};

struct Capabilities {
  uint8_t protocol_version;
  uint32_t schema_hash;
  RobotKind robot;
  uint8_t fw_major;
  uint8_t fw_minor;
  uint8_t fw_patch;
  uint8_t reset_cause;  // the board's reset-cause register (MCUSR on the AVR), 0 where unknown
  SensorKind sensor;
  uint16_t accel_lsb_per_g;
  uint16_t heartbeat_timeout_ms;
  uint32_t nonce_echo;
  uint8_t joint_count;
  JointSpec joints[kMaxJoints];
};

struct Heartbeat {
  NodeState state;
  FaultCode last_fault;
  uint16_t bad_frames;    // frames dropped by the receiver (CRC, COBS, length, overflow, type)
  uint16_t rx_overruns;   // bytes the UART lost before the receiver saw them
  uint32_t uptime_ms;
  uint32_t challenge;     // what the next HELLO's auth must answer; 0 on boards without a secret
};

struct JointCommand {
  CommandMode mode;
  uint16_t duration_ms;  // 0 = as fast as the joints' rate limits allow
  uint8_t count;
  int16_t targets[kMaxJoints];
};

// Flags of SENSOR_SAMPLE.
constexpr uint8_t kSampleClamped = 0x01;      // the command was clamped to a soft limit
constexpr uint8_t kSampleEstopped = 0x02;     // the node is e-stopped; the command did not run
constexpr uint8_t kSampleSensorFault = 0x04;  // accel values are stale
constexpr uint8_t kSampleMoved = 0x08;        // at least one joint changed position

struct SensorSample {
  uint32_t sample_counter;
  uint32_t device_time_us;  // wraps every 71.6 minutes
  int16_t accel_raw[3];
  uint16_t accel_lsb_per_g;
  uint8_t command_seq;      // sequence number of the last JOINT_COMMAND applied
  uint8_t flags;
  uint8_t joint_count;
  int16_t positions[kMaxJoints];
};

struct Ack {
  uint8_t ref_seq;
  MsgType ref_type;
  Status status;
};

// Version fields are filled on VersionMismatch / SchemaMismatch so both sides can say what they run.
struct Nack {
  uint8_t ref_seq;
  MsgType ref_type;
  Status status;
  uint8_t board_version;
  uint8_t host_version;
  uint32_t board_schema;
  uint32_t host_schema;
  uint32_t owner_addr;  // on InUse: the owning host's IPv4 address (host byte order), else 0
  uint16_t owner_port;  // on InUse: its TCP port, else 0
};

struct Estop {
  uint8_t reason;
};

struct ClearEstop {};

struct Fault {
  FaultCode code;
  uint16_t detail;
};

struct ConfigSet {
  ConfigKey key;
  int32_t value;
};

struct ConfigGet {
  ConfigKey key;
};

struct ConfigValue {
  ConfigKey key;
  Status status;
  int32_t value;
};

// --- schema --------------------------------------------------------------------------------------

// FNV-1a (32 bit) over a NUL-terminated string; constexpr so the hash costs nothing on the board.
constexpr uint32_t fnv1a(const char* s, uint32_t h = 2166136261u) {
  while (*s) {
    h ^= static_cast<uint8_t>(*s++);
    h *= 16777619u;
  }
  return h;
}

// One line per message: name, then its fields in wire order. "[count]" marks a counted array.
constexpr const char* kMessageSchema[kMsgTypeCount] = {
    "",
    "HELLO u8:protocol_version u32:schema_hash u32:nonce u8:flags u8[8]:auth",
    "CAPABILITIES u8:protocol_version u32:schema_hash u8:robot u8:fw_major u8:fw_minor u8:fw_patch "
    "u8:reset_cause u8:sensor u16:accel_lsb_per_g u16:heartbeat_timeout_ms u32:nonce_echo "
    "u8:joint_count [joint_count]{u8:kind i16:min i16:max}",
    "HEARTBEAT u8:state u8:last_fault u16:bad_frames u16:rx_overruns u32:uptime_ms u32:challenge",
    "JOINT_COMMAND u8:mode u16:duration_ms u8:count [count]i16:targets",
    "SENSOR_SAMPLE u32:sample_counter u32:device_time_us i16:accel_x i16:accel_y i16:accel_z "
    "u16:accel_lsb_per_g u8:command_seq u8:flags u8:joint_count [joint_count]i16:positions",
    "ACK u8:ref_seq u8:ref_type u8:status",
    "NACK u8:ref_seq u8:ref_type u8:status u8:board_version u8:host_version u32:board_schema "
    "u32:host_schema u32:owner_addr u16:owner_port",
    "ESTOP u8:reason",
    "CLEAR_ESTOP",
    "FAULT u8:code u16:detail",
    "CONFIG_SET u8:key i32:value",
    "CONFIG_GET u8:key",
    "CONFIG_VALUE u8:key u8:status i32:value",
};

constexpr uint32_t schema_hash() {
  uint32_t h = 2166136261u;
  for (uint8_t t = 1; t < kMsgTypeCount; ++t) {
    h = fnv1a(kMessageSchema[t], h);
    h = fnv1a("\n", h);
  }
  return h;
}
constexpr uint32_t kSchemaHash = schema_hash();

// The per-type byte that seeds a frame's CRC (MAVLink's CRC_EXTRA idea): a peer whose definition of
// a message differs computes another seed and rejects the frame instead of misreading it.
constexpr uint8_t crc_seed(MsgType type) {
  const uint8_t t = static_cast<uint8_t>(type);
  if (t == 0 || t >= kMsgTypeCount) return 0;
  const uint32_t h = fnv1a(kMessageSchema[t]);
  return static_cast<uint8_t>(h ^ (h >> 8) ^ (h >> 16) ^ (h >> 24));
}

// crc_seed() for every type id, evaluated by the compiler. frame_crc() looks seeds up here: calling
// crc_seed() with a type known only at run time made the ATmega2560 hash a schema line on every
// frame (16 400 cycles, 1 ms, for a SENSOR_SAMPLE: its encode went from 24 260 to 7 900 cycles under
// simavr) and kept all of kMessageSchema in SRAM. The
// constexpr variable forces compile-time evaluation, so only these 14 bytes reach the board.
struct CrcSeedTable {
  uint8_t seed[kMsgTypeCount];
};
constexpr CrcSeedTable make_crc_seed_table() {
  CrcSeedTable table{};
  for (uint8_t t = 0; t < kMsgTypeCount; ++t) table.seed[t] = crc_seed(static_cast<MsgType>(t));
  return table;
}
constexpr CrcSeedTable kCrcSeeds = make_crc_seed_table();

constexpr bool is_known_type(uint8_t t) { return t >= 1 && t < kMsgTypeCount; }

const char* msg_type_name(MsgType type);
const char* status_name(Status status);
const char* fault_name(FaultCode code);
const char* node_state_name(NodeState state);
const char* robot_kind_name(RobotKind kind);
bool is_known_config_key(ConfigKey key);

// --- payload codecs --------------------------------------------------------------------------------
// encode_payload writes the fields in schema order; decode_payload reads them and fails on a short,
// long or out-of-range payload (a counted array longer than kMaxJoints, an enum value we do not know).

void encode_payload(const Hello& m, Writer& w);
void encode_payload(const Capabilities& m, Writer& w);
void encode_payload(const Heartbeat& m, Writer& w);
void encode_payload(const JointCommand& m, Writer& w);
void encode_payload(const SensorSample& m, Writer& w);
void encode_payload(const Ack& m, Writer& w);
void encode_payload(const Nack& m, Writer& w);
void encode_payload(const Estop& m, Writer& w);
void encode_payload(const ClearEstop& m, Writer& w);
void encode_payload(const Fault& m, Writer& w);
void encode_payload(const ConfigSet& m, Writer& w);
void encode_payload(const ConfigGet& m, Writer& w);
void encode_payload(const ConfigValue& m, Writer& w);

GAITLAB_NODISCARD bool decode_payload(Reader& r, Hello& m);
GAITLAB_NODISCARD bool decode_payload(Reader& r, Capabilities& m);
GAITLAB_NODISCARD bool decode_payload(Reader& r, Heartbeat& m);
GAITLAB_NODISCARD bool decode_payload(Reader& r, JointCommand& m);
GAITLAB_NODISCARD bool decode_payload(Reader& r, SensorSample& m);
GAITLAB_NODISCARD bool decode_payload(Reader& r, Ack& m);
GAITLAB_NODISCARD bool decode_payload(Reader& r, Nack& m);
GAITLAB_NODISCARD bool decode_payload(Reader& r, Estop& m);
GAITLAB_NODISCARD bool decode_payload(Reader& r, ClearEstop& m);
GAITLAB_NODISCARD bool decode_payload(Reader& r, Fault& m);
GAITLAB_NODISCARD bool decode_payload(Reader& r, ConfigSet& m);
GAITLAB_NODISCARD bool decode_payload(Reader& r, ConfigGet& m);
GAITLAB_NODISCARD bool decode_payload(Reader& r, ConfigValue& m);

// Message type of each struct, for the typed frame helpers in frame.hpp.
template <typename T> struct MessageType;
#define GAITLAB_MESSAGE_TYPE(T)                        \
  template <> struct MessageType<T> {                  \
    static constexpr MsgType value = MsgType::T;       \
  };
GAITLAB_MESSAGE_TYPE(Hello)
GAITLAB_MESSAGE_TYPE(Capabilities)
GAITLAB_MESSAGE_TYPE(Heartbeat)
GAITLAB_MESSAGE_TYPE(JointCommand)
GAITLAB_MESSAGE_TYPE(SensorSample)
GAITLAB_MESSAGE_TYPE(Ack)
GAITLAB_MESSAGE_TYPE(Nack)
GAITLAB_MESSAGE_TYPE(Estop)
GAITLAB_MESSAGE_TYPE(ClearEstop)
GAITLAB_MESSAGE_TYPE(Fault)
GAITLAB_MESSAGE_TYPE(ConfigSet)
GAITLAB_MESSAGE_TYPE(ConfigGet)
GAITLAB_MESSAGE_TYPE(ConfigValue)
#undef GAITLAB_MESSAGE_TYPE

}  // namespace proto
}  // namespace gaitlab
