// Writes one online raw clip: <data_root>/<dataset>/<n>/ (the SurgSync raw clip format).
//
// Frames are written under a provisional index (the packet's seq: admission order, which is
// reference stamp order), each file through a hidden temp file + rename, time_syn last. Packets
// lost on the way (queue overflow, write error, stop) leave gaps; finalize() removes every file of
// an incomplete frame and renumbers the complete ones 0..n-1 in seq order, so the finished clip has
// contiguous indices in stamp order and no partial frame. `.recording_in_progress` marks a clip
// that is being written (or was cut short by a crash or a full disk) until markFinished().
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "surgsync/online/clip_frame.h"
#include "surgsync/online/packet.h"
#include "surgsync/online/png_encoder.h"
#include "surgsync/recorder/jpeg.h"
#include "surgsync/recorder/stream_table.h"

namespace surgsync {
namespace online {

struct FrameFolder {
  std::string path;       // relative to the clip: "image/left", "kinematic/PSM1", "time_syn"
  std::string extension;  // ".png" or ".json"
};

// Every per-frame folder of a clip recording `streams`, time_syn last (it is written last).
std::vector<FrameFolder> frameFolders(const std::vector<recorder::StreamSpec>& streams);

class ClipWriter {
 public:
  // jpeg_decode: how compressed cameras' frames are decoded before their PNG (~jpeg_decode).
  explicit ClipWriter(std::vector<recorder::StreamSpec> streams,
                      recorder::JpegDecodeMethod jpeg_decode = recorder::JpegDecodeMethod::kAccurate);

  // Creates the next free <data_root>/<dataset>/<n>/ with every folder, the marker and 256 KiB held
  // for the files of the end (released by finalize(): a full disk still takes the report).
  bool open(const std::string& data_root, const std::string& dataset, std::string* error);
  const std::string& clipDir() const { return clip_dir_; }

  // Writes one frame under index packet.seq. Safe to call from several threads at once for
  // different packets (each writer thread brings its own encoder). `bytes` gets the bytes written.
  bool writeFrame(const Packet& packet, PngEncoder* encoder, NonFiniteCounter* non_finite,
                  uint64_t* bytes, std::string* error);

  // Removes files of frames not in `complete_seqs` (sorted ascending) and stray temp files, then
  // renames frame complete_seqs[k] to index k.
  bool finalize(const std::vector<uint64_t>& complete_seqs, std::string* error);
  // Removes the in-progress marker: the clip is finished.
  bool markFinished(std::string* error);
  // Keeps the in-progress marker (the clip stays unfinished) and writes why into it.
  bool markCutShort(const std::string& reason, std::string* error);

  // Clip-root relative output helpers (atomic).
  bool writeJson(const std::string& relative_path, const nlohmann::json& value,
                 std::string* error) const;
  bool writeText(const std::string& relative_path, const std::string& text,
                 std::string* error) const;

 private:
  std::string framePath(const FrameFolder& folder, uint64_t index) const;

  std::vector<recorder::StreamSpec> streams_;
  recorder::JpegDecodeMethod jpeg_decode_;
  std::vector<FrameFolder> folders_;
  std::vector<std::string> arms_;
  std::string clip_dir_;
};

}  // namespace online
}  // namespace surgsync
