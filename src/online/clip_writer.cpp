#include "surgsync/online/clip_writer.h"

#include <algorithm>
#include <filesystem>
#include <unordered_set>

#include "surgsync/recorder/file_io.h"
#include "surgsync/recorder/jpeg.h"

namespace fs = std::filesystem;

namespace surgsync {
namespace online {

using recorder::StreamSpec;

namespace {

constexpr char kInProgressMarker[] = ".recording_in_progress";
// Space held for the files written at the end (report, calibration, cut-short marker): a disk that
// fills during the recording must still take them. A temp file in a frame folder, so that
// finalize() frees it (and a crashed clip's repair removes it) like any partial write.
constexpr char kSpaceReserve[] = "time_syn/.space_reserve.tmp";
constexpr size_t kSpaceReserveBytes = 256 * 1024;

// The raw clip's annotation folders written with every frame.
const std::vector<std::string>& annotationFolders() {
  static const std::vector<std::string> folders = {
      "annotation/contact_detection", "annotation/phase", "annotation/step"};
  return folders;
}

std::vector<std::string> armsOf(const std::vector<StreamSpec>& streams) {
  std::vector<std::string> arms;
  for (const StreamSpec& spec : streams) {
    if (spec.arm_row && std::find(arms.begin(), arms.end(), spec.arm) == arms.end()) {
      arms.push_back(spec.arm);
    }
  }
  return arms;
}

}  // namespace

std::vector<FrameFolder> frameFolders(const std::vector<StreamSpec>& streams) {
  std::vector<FrameFolder> folders;
  for (const StreamSpec& spec : streams) {
    if (spec.camera_row) folders.push_back({spec.camera_row->online_image_dir, ".png"});
  }
  for (const std::string& arm : armsOf(streams)) folders.push_back({"kinematic/" + arm, ".json"});
  for (const std::string& folder : annotationFolders()) folders.push_back({folder, ".json"});
  folders.push_back({"time_syn", ".json"});
  return folders;
}

ClipWriter::ClipWriter(std::vector<StreamSpec> streams, recorder::JpegDecodeMethod jpeg_decode)
    : streams_(std::move(streams)),
      jpeg_decode_(jpeg_decode),
      folders_(frameFolders(streams_)),
      arms_(armsOf(streams_)) {}

bool ClipWriter::open(const std::string& data_root, const std::string& dataset,
                      std::string* error) {
  clip_dir_ = recorder::createNextIndexedDir((fs::path(data_root) / dataset).string(), error);
  if (clip_dir_.empty()) return false;
  std::error_code ec;
  std::vector<std::string> folders = {"camera_calibration", "hand_eye_calibration"};
  for (const FrameFolder& folder : folders_) folders.push_back(folder.path);
  for (const std::string& folder : folders) {
    fs::create_directories(fs::path(clip_dir_) / folder, ec);
    if (ec) {
      *error = "cannot create " + (fs::path(clip_dir_) / folder).string() + ": " + ec.message();
      return false;
    }
  }
  if (!writeText(kSpaceReserve, std::string(kSpaceReserveBytes, '\0'), error)) return false;
  return writeText(kInProgressMarker, "online_recorder is writing this clip\n", error);
}

std::string ClipWriter::framePath(const FrameFolder& folder, uint64_t index) const {
  return (fs::path(clip_dir_) / folder.path / (std::to_string(index) + folder.extension)).string();
}

bool ClipWriter::writeFrame(const Packet& packet, PngEncoder* encoder, NonFiniteCounter* non_finite,
                            uint64_t* bytes, std::string* error) {
  *bytes = 0;
  // One decoded image and one PNG buffer per writer thread, reused: a fresh 6 MB allocation per
  // 1080p image is a fresh mapping, and its page faults cost about as much as the decode.
  thread_local cv::Mat decoded;
  thread_local recorder::ByteBuffer png;
  thread_local recorder::WrittenFiles written_pngs;
  for (const StreamSpec& spec : streams_) {
    if (!spec.camera_row) continue;
    const auto& sample = packet.samples.at(spec.index);
    const auto* frame = sample ? std::get_if<recorder::ImageFrame>(&*sample) : nullptr;
    if (!frame) {
      *error = "packet " + std::to_string(packet.seq) + " has no " + spec.id + " image";
      return false;
    }
    // A compressed camera's frame is decoded here, on the writer thread, just before its PNG:
    // frames that are never written are never decoded.
    // Decoded straight to RGB, the PNG's own order: the encoder then swaps no channels.
    const bool compressed = frame->isCompressed();
    if (compressed && !recorder::decodeToRgb(*frame, &decoded, error, jpeg_decode_)) {
      *error = spec.id + " image of packet " + std::to_string(packet.seq) + ": " + *error;
      return false;
    }
    const cv::Mat& pixels = compressed ? decoded : frame->bgr;
    if (!encoder->encode(pixels, &png, error, compressed)) {
      *error = spec.id + " image of packet " + std::to_string(packet.seq) + ": " + *error;
      return false;
    }
    const FrameFolder folder{spec.camera_row->online_image_dir, ".png"};
    if (!recorder::writeFileAtomic(framePath(folder, packet.seq), png.data(), png.size(), error,
                                   &written_pngs)) {
      return false;
    }
    *bytes += png.size();
  }
  auto writeFrameJson = [&](const std::string& folder, const nlohmann::json& value) {
    const std::string text = value.dump();
    *bytes += text.size();
    return recorder::writeFileAtomic(framePath({folder, ".json"}, packet.seq), text, error);
  };
  for (const std::string& arm : arms_) {
    if (!writeFrameJson("kinematic/" + arm, kinematicJson(arm, streams_, packet, non_finite))) {
      return false;
    }
  }
  if (!writeFrameJson("annotation/contact_detection", contactJson(streams_, packet)) ||
      !writeFrameJson("annotation/phase", nullPhaseJson()) ||
      !writeFrameJson("annotation/step", nullStepJson())) {
    return false;
  }
  // Last: a frame with a time_syn file has all its other files.
  return writeFrameJson("time_syn", timeSynJson(streams_, packet));
}

bool ClipWriter::finalize(const std::vector<uint64_t>& complete_seqs, std::string* error) {
  const std::unordered_set<uint64_t> complete(complete_seqs.begin(), complete_seqs.end());
  std::error_code ec;
  for (const FrameFolder& folder : folders_) {
    const fs::path dir = fs::path(clip_dir_) / folder.path;
    std::vector<fs::path> doomed;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      const std::string name = entry.path().filename().string();
      const std::string stem = entry.path().stem().string();
      const bool is_temp = name.size() > 4 && name.front() == '.' &&
                           name.compare(name.size() - 4, 4, ".tmp") == 0;
      const bool is_frame = !stem.empty() &&
                            stem.find_first_not_of("0123456789") == std::string::npos &&
                            entry.path().extension() == folder.extension;
      if (is_temp || (is_frame && complete.count(std::stoull(stem)) == 0)) {
        doomed.push_back(entry.path());
      }
    }
    if (ec) {
      *error = "cannot list " + dir.string() + ": " + ec.message();
      return false;
    }
    for (const fs::path& path : doomed) fs::remove(path, ec);
  }
  // Ascending order never overwrites: complete_seqs[k] >= k, and the frame that held index k
  // (if complete) was complete_seqs[j] with j <= k, already moved.
  for (size_t k = 0; k < complete_seqs.size(); ++k) {
    if (complete_seqs[k] == k) continue;
    for (const FrameFolder& folder : folders_) {
      fs::rename(framePath(folder, complete_seqs[k]), framePath(folder, k), ec);
      if (ec) {
        *error = "cannot renumber " + framePath(folder, complete_seqs[k]) + ": " + ec.message();
        return false;
      }
    }
  }
  return true;
}

bool ClipWriter::markFinished(std::string* error) {
  std::error_code ec;
  fs::remove(fs::path(clip_dir_) / kInProgressMarker, ec);
  if (ec) {
    *error = "cannot remove the in-progress marker: " + ec.message();
    return false;
  }
  return true;
}

bool ClipWriter::markCutShort(const std::string& reason, std::string* error) {
  return writeText(kInProgressMarker, "online_recorder stopped before the end: " + reason + "\n",
                   error);
}

bool ClipWriter::writeJson(const std::string& relative_path, const nlohmann::json& value,
                           std::string* error) const {
  return writeText(relative_path, value.dump(2) + "\n", error);
}

bool ClipWriter::writeText(const std::string& relative_path, const std::string& text,
                           std::string* error) const {
  return recorder::writeFileAtomic((fs::path(clip_dir_) / relative_path).string(), text, error);
}

}  // namespace online
}  // namespace surgsync
