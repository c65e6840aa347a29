// The temporary files of AtomicFiles not yet committed, kept where a signal handler can reach
// them: fixed slots of path bytes, claimed and released through atomics, so that removing them
// needs nothing a handler may not call (no allocation, no lock).
#ifndef V4D_SRC_TEMPORARY_FILES_H_
#define V4D_SRC_TEMPORARY_FILES_H_

namespace v4d::detail {

// Records `path`; returns its slot, or -1 when every slot is taken or the path is too long (the
// file is then not removed on a signal, nothing else changes).
int register_temporary(const char* path);
// Forgets the slot (no-op for -1). Call after the file was renamed or removed.
void unregister_temporary(int slot);
// Unlinks every recorded file. Async-signal-safe.
void remove_registered_temporaries();

}  // namespace v4d::detail

#endif  // V4D_SRC_TEMPORARY_FILES_H_
