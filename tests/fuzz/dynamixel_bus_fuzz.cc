// Bus transactions (both protocols) against a link that answers with arbitrary bytes: a reply is
// data only when it is whole, from the ID asked and of the length asked; nothing crashes, hangs
// or hands on a wrong-sized read.
#include <algorithm>
#include <cstdlib>
#include <string>

#include "ijpf/dynamixel/bus.h"

using namespace ijpf::dynamixel;

namespace {

// The wire: what the bus writes is dropped, what it reads comes from the fuzz input.
class ScriptedLink : public ByteLink {
 public:
  ScriptedLink(const std::uint8_t* data, std::size_t size, std::size_t chunk) : data_(data), size_(size), chunk_(chunk) {}
  const std::string& path() const override { return name_; }
  void write(const std::uint8_t*, std::size_t) override {}
  std::size_t read(std::uint8_t* out, std::size_t capacity, double) override {
    const std::size_t n = std::min({capacity, chunk_, size_ - at_});
    std::copy(data_ + at_, data_ + at_ + n, out);
    at_ += n;
    return n;
  }
  void flush() override {}

 private:
  const std::uint8_t* data_;
  std::size_t size_, chunk_, at_ = 0;
  std::string name_ = "fuzz-link";
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  const Protocol p = data[0] & 1 ? Protocol::k2 : Protocol::k1;
  const int op = data[1] % 4;
  const std::uint8_t id = 1 + data[2] % 4;
  ScriptedLink link(data + 4, size - 4, 1 + data[3] % 32);
  BusSettings settings;
  settings.timeout_s = 1e-4;  // the script has answered at once or not at all
  settings.retries = data[3] >> 7;
  Bus bus(&link, p, settings);
  switch (op) {
    case 0: {
      std::uint16_t model = 0;
      bus.ping(id, &model);
      break;
    }
    case 1: {
      Bytes out;
      const std::uint16_t length = 1 + data[2] % 4;
      if (bus.read(id, 132, length, &out).ok() && out.size() != length) std::abort();
      break;
    }
    case 2:
      bus.write(id, 116, {0x00, 0x08, 0x00, 0x00});
      break;
    case 3: {
      std::vector<Bytes> out;
      const std::vector<std::uint8_t> ids = {1, 2, 3};
      if (bus.sync_read(ids, 132, 4, &out).ok())
        for (const Bytes& b : out)
          if (b.size() != 4) std::abort();
      break;
    }
  }
  return 0;
}
