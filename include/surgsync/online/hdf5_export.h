// One HDF5 file per clip with the same content as the finished raw clip (~hdf5 parameter).
// Written from the clip's own files after finalization, so both hold exactly the same frames.
//
// Layout of <clip>/clip.h5 (format "surgsync-clip-hdf5", version 1; N = frames):
//   attributes on /:  format, format_version, meta_data (meta_data.json text)
//   /image/<camera>                     uint8  [N, H, W, 3]  BGR, one chunk per frame
//   /time_syn/<stream file stem>        int64  [N]           header stamp in ns, 0 = absent
//                                                            (stems: left, PSM1_measured_js, ...)
//   /kinematic/<ARM>/<key>/<field>      float64 [N, k]       key as in kinematic/<ARM>/<i>.json
//                                                            (measured_js, jaw_measured_data...),
//                                                            field position, velocity, effort,
//                                                            orientation, linear, angular
//   /kinematic/<PSM>/measured_frequency float64 [N]          Hz (0 where the frame has none)
//   /annotation/contact_detection/<PSM> int8   [N]
//   /camera_calibration/<file name>     string               the file's text
#pragma once

#include <string>
#include <vector>

#include "surgsync/recorder/stream_table.h"

namespace surgsync {
namespace online {

// Reads the finalized clip at `clip_dir` (recorded with `streams`) and writes `<clip_dir>/clip.h5`
// through a temp file. Returns false with a reason.
bool exportClipToHdf5(const std::string& clip_dir, const std::vector<recorder::StreamSpec>& streams,
                      std::string* error);

}  // namespace online
}  // namespace surgsync
