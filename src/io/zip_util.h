// Reading one member of a zip archive (libzip) without trusting its header: the bytes are
// inflated in chunks, never more than the limit the caller gives, and a member whose data is
// longer or shorter than its declared size is rejected. A zip bomb or a member that lies about
// its size costs at most `max_bytes` of memory (docs/reliability.md).
#pragma once

#include <zip.h>

#include <cstdint>
#include <string>

namespace stmc::io {

// The member at `index` (`where` names it in messages, e.g. "archive.npz: member 'poses.npy'").
// Error(kFormat) when it is larger than `max_bytes` (the message says "more than " + `limit`,
// e.g. "the 256 MiB allowed for ..."), its data does not match its declared size, or it cannot
// be inflated.
std::string read_zip_member(zip_t* za, zip_uint64_t index, const std::string& where,
                            uint64_t max_bytes, const std::string& limit);

}  // namespace stmc::io
