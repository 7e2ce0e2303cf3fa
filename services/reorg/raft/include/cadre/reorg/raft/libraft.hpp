// libraft's C API for C++: raft.h (0.15) has no extern "C" guards, so including it bare from
// C++ declares C++-mangled functions that do not link (undefined reference to
// `raft_free(void*)`). Include this header instead of <raft.h>, before anything else that
// includes <raft.h> (its include guard makes the first inclusion win).
//
//   #include "cadre/reorg/raft/libraft.hpp"
//   void* p = raft_malloc(16); raft_free(p);
//
// Thread-safety: declarations only.
#pragma once

extern "C" {
#include <raft.h>
}
