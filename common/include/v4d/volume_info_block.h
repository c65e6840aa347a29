// The geometry and metadata of a VolumeInfo as both containers store them: spacing, units,
// voxel-to-world affine, time step and offset, value scaling, then the metadata entries. In MVD
// this is the file header from offset 56 (spec/mvd.md §File header); DLLO reuses the layout.
#ifndef V4D_VOLUME_INFO_BLOCK_H_
#define V4D_VOLUME_INFO_BLOCK_H_

#include "v4d/byte_io.h"
#include "v4d/volume.h"

namespace v4d {

// Writes spacing … scale_intercept (196 bytes), then metadata_count and the entries.
void write_volume_info_block(ByteWriter& w, const VolumeInfo& info);

// Reads the same into `info` (dims, type and anything before the block are the caller's). A
// failure is left in `r` with the field and its offset named: a spacing, affine, time or scaling
// number out of its range, a unit code out of range, a metadata count the remaining bytes cannot
// hold, a duplicate key. The caller still runs VolumeInfo::validate once dims and type are set.
void read_volume_info_block(ByteReader& r, VolumeInfo& info);

}  // namespace v4d

#endif  // V4D_VOLUME_INFO_BLOCK_H_
