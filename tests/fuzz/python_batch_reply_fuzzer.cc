// Fuzzes the Python client's compiled Batch reply reader (client/python/native/batch_reply.h,
// which Python loads uninstrumented, so only this target runs it under the sanitizers) against
// libprotobuf's parse of the same bytes as a pong.v1.Response. An input is the reply's bytes.
// Besides "never crashes":
// - whatever the reader accepts, protobuf parses as a Response with that request id holding a
//   BatchReply of exactly `count` results, each an Observation, with the values and frame data
//   the reader wrote;
// - a reply that protobuf parses as such, serialized again by protobuf (its canonical form,
//   unknown fields dropped), the reader accepts with the same values: it declines no reply the
//   server sends; and with another count or request id it declines it.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <google/protobuf/stubs/logging.h>

#include "client/python/native/batch_reply.h"
#include "pong/common/check.h"
#include "pong/v1/pong.pb.h"

namespace {

// The outputs of one read, sized for `count` items of a reply of `size` bytes, and item i's
// values in them (batch_reply.h).
struct Arrays {
  Arrays(size_t count, size_t size)
      : count(count), values(9 * count), flags(2 * count), data(size) {}

  template <typename T>
  T Value(size_t k, size_t i) const {
    T value;
    std::memcpy(&value, &values[k * count + i], sizeof value);
    return value;
  }
  uint64_t world_id(size_t i) const { return Value<uint64_t>(0, i); }
  double reward(size_t i) const { return Value<double>(1, i); }
  int64_t episode(size_t i) const { return Value<int64_t>(2, i); }
  int64_t step(size_t i) const { return Value<int64_t>(3, i); }
  int64_t width(size_t i) const { return Value<int64_t>(4, i); }
  int64_t height(size_t i) const { return Value<int64_t>(5, i); }
  int64_t encoding(size_t i) const { return Value<int64_t>(6, i); }
  int64_t data_size(size_t i) const { return Value<int64_t>(7, i); }
  uint64_t number(size_t i) const { return Value<uint64_t>(8, i); }
  uint8_t terminated(size_t i) const { return flags[i]; }
  uint8_t truncated(size_t i) const { return flags[count + i]; }

  size_t count;
  std::vector<uint64_t> values;
  std::vector<uint8_t> flags;
  std::vector<uint8_t> data;
};

// Reads `bytes` for `count` items; -1 when the reader declines.
int64_t Read(const std::string& bytes, uint64_t request_id, int64_t count, Arrays& arrays) {
  return PongBatchReplyRead(reinterpret_cast<const uint8_t*>(bytes.data()),
                            static_cast<int64_t>(bytes.size()), request_id, count,
                            arrays.values.data(), arrays.flags.data(), arrays.data.data());
}

// Whether `response` is what the reader reads: a BatchReply whose every result is an
// Observation.
bool AllObservations(const pong::v1::Response& response) {
  if (response.result_case() != pong::v1::Response::kBatch) return false;
  for (const auto& result : response.batch().results()) {
    if (result.result_case() != pong::v1::BatchResult::kObservation) return false;
  }
  return true;
}

// Checks that what the reader wrote (`data_bytes` of frame data) is `response`'s results.
void CheckEqual(const pong::v1::Response& response, const Arrays& arrays, int64_t data_bytes) {
  int64_t offset = 0;
  for (int i = 0; i < response.batch().results_size(); ++i) {
    const pong::v1::Observation& o = response.batch().results(i).observation();
    const auto k = static_cast<size_t>(i);
    P2P_CHECK(arrays.world_id(k) == o.world_id());
    const double reward = o.reward();
    const double read = arrays.reward(k);
    P2P_CHECK(std::memcmp(&read, &reward, sizeof reward) == 0);  // NaNs too
    P2P_CHECK(arrays.terminated(k) == (o.terminated() ? 1 : 0));
    P2P_CHECK(arrays.truncated(k) == (o.truncated() ? 1 : 0));
    P2P_CHECK(arrays.episode(k) == o.episode() && arrays.step(k) == o.step());
    P2P_CHECK(arrays.width(k) == o.frame().width() && arrays.height(k) == o.frame().height());
    P2P_CHECK(arrays.encoding(k) == static_cast<int64_t>(o.frame().encoding()));
    P2P_CHECK(arrays.number(k) == o.frame().number());
    const std::string& data = o.frame().data();
    P2P_CHECK(arrays.data_size(k) == static_cast<int64_t>(data.size()));
    P2P_CHECK(data.empty() ||
              std::memcmp(arrays.data.data() + offset, data.data(), data.size()) == 0);
    offset += static_cast<int64_t>(data.size());
  }
  P2P_CHECK(offset == data_bytes);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  pong::v1::Response response;
  const bool parsed = response.ParseFromString(bytes);
  const bool readable = parsed && AllObservations(response);
  const int64_t count = readable ? response.batch().results_size() : 1;
  const uint64_t request_id = parsed ? response.request_id() : 0;

  Arrays arrays(static_cast<size_t>(count), size);
  const int64_t written = Read(bytes, request_id, count, arrays);
  if (written >= 0) {
    P2P_CHECK(readable && response.request_id() == request_id);
    CheckEqual(response, arrays, written);
  }
  if (!readable) return 0;

  response.DiscardUnknownFields();
  const std::string canonical = response.SerializeAsString();
  Arrays again(static_cast<size_t>(count), canonical.size());
  const int64_t rewritten = Read(canonical, request_id, count, again);
  P2P_CHECK(rewritten >= 0);
  CheckEqual(response, again, rewritten);
  Arrays more(static_cast<size_t>(count) + 1, canonical.size());
  P2P_CHECK(Read(canonical, request_id, count + 1, more) < 0);
  P2P_CHECK(Read(canonical, request_id + 1, count, again) < 0);
  return 0;
}
