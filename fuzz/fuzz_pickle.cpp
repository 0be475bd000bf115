// The pickle machine and the checkpoint reader on top (io/pickle.cpp, io/torch_checkpoint.cpp):
// an input starting with "PK" is a torch.save zip; anything else is a data.pkl whose persistent
// ids all resolve to one storage of 64 floats, read as a state dict.
#include <memory>

#include "fuzz_support.h"
#include "io/pickle.h"
#include "io/torch_checkpoint.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace stmc::io;
  const std::string s = stmc::fuzz::input(data, size);
  stmc::fuzz::expect_clean([&] {
    TorchFile f;
    if (s.size() >= 2 && s[0] == 'P' && s[1] == 'K') {
      f = parse_torch_file(s, "fuzz.pt");
    } else {
      f.label = "fuzz.pkl";
      TensorData st;
      st.dtype = DType::kF32;
      st.shape = {64};
      st.bytes.assign(64 * 4, '\1');
      f.storages.push_back(st);
      f.root = unpickle(
          s,
          [](const PickleRef&) {
            auto v = std::make_shared<PickleValue>();
            v->kind = PickleValue::Kind::kOpaque;
            v->i = 0;
            return v;
          },
          "fuzz.pkl");
    }
    if (torch_value_is_tensor(*f.root)) {
      (void)torch_value_to_tensor(f, *f.root, "root");
    } else {
      (void)torch_state_dict(f);
    }
  });
  return 0;
}
