#include "surgsync/online/hdf5_export.h"

#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "surgsync/online/clip_writer.h"

namespace fs = std::filesystem;

namespace surgsync {
namespace online {

using nlohmann::json;
using recorder::StreamSpec;

namespace {

constexpr char kFormat[] = "surgsync-clip-hdf5";
constexpr int kFormatVersion = 1;

// Closes an HDF5 handle at scope exit.
struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  ~Handle() {
    if (id >= 0) close(id);
  }
};

bool readText(const fs::path& path, std::string* text, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = "cannot read " + path.string();
    return false;
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  *text = buffer.str();
  return true;
}

bool readJson(const fs::path& path, json* value, std::string* error) {
  std::string text;
  if (!readText(path, &text, error)) return false;
  try {
    *value = json::parse(text);
  } catch (const json::exception& err) {
    *error = path.string() + ": " + err.what();
    return false;
  }
  return true;
}

class Hdf5File {
 public:
  explicit Hdf5File(const std::string& path)
      : file_{H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose},
        link_{H5Pcreate(H5P_LINK_CREATE), H5Pclose} {
    H5Pset_create_intermediate_group(link_.id, 1);
  }
  bool ok() const { return file_.id >= 0; }

  // A dataset at `path` (intermediate groups created). chunk: empty = contiguous.
  hid_t create(const std::string& path, hid_t type, const std::vector<hsize_t>& dims,
               const std::vector<hsize_t>& chunk) {
    Handle space{H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose};
    Handle create_props{H5Pcreate(H5P_DATASET_CREATE), H5Pclose};
    if (!chunk.empty()) H5Pset_chunk(create_props.id, static_cast<int>(chunk.size()), chunk.data());
    return H5Dcreate2(file_.id, path.c_str(), type, space.id, link_.id, create_props.id,
                      H5P_DEFAULT);
  }

  template <typename T>
  bool write(const std::string& path, hid_t type, const std::vector<hsize_t>& dims,
             const std::vector<T>& data) {
    Handle dataset{create(path, type, dims, {}), H5Dclose};
    return dataset.id >= 0 &&
           H5Dwrite(dataset.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) >= 0;
  }

  bool writeString(const std::string& path, const std::string& text) {
    Handle type{H5Tcopy(H5T_C_S1), H5Tclose};
    H5Tset_size(type.id, std::max<size_t>(1, text.size()));
    Handle space{H5Screate(H5S_SCALAR), H5Sclose};
    Handle dataset{H5Dcreate2(file_.id, path.c_str(), type.id, space.id, link_.id, H5P_DEFAULT,
                              H5P_DEFAULT),
                   H5Dclose};
    return dataset.id >= 0 &&
           H5Dwrite(dataset.id, type.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.c_str()) >= 0;
  }

  bool attribute(const std::string& name, const std::string& text) {
    Handle type{H5Tcopy(H5T_C_S1), H5Tclose};
    H5Tset_size(type.id, std::max<size_t>(1, text.size()));
    Handle space{H5Screate(H5S_SCALAR), H5Sclose};
    Handle attr{H5Acreate2(file_.id, name.c_str(), type.id, space.id, H5P_DEFAULT, H5P_DEFAULT),
                H5Aclose};
    return attr.id >= 0 && H5Awrite(attr.id, type.id, text.c_str()) >= 0;
  }

  bool attribute(const std::string& name, int value) {
    Handle space{H5Screate(H5S_SCALAR), H5Sclose};
    Handle attr{H5Acreate2(file_.id, name.c_str(), H5T_NATIVE_INT, space.id, H5P_DEFAULT,
                           H5P_DEFAULT),
                H5Aclose};
    return attr.id >= 0 && H5Awrite(attr.id, H5T_NATIVE_INT, &value) >= 0;
  }

 private:
  Handle file_;
  Handle link_;
};

int64_t stampNs(const json& stamp) {
  return stamp.at("sec").get<int64_t>() * 1000000000 + stamp.at("nsec").get<int64_t>();
}

// A kinematic record flattened to "<key>/<field>" -> values ("jaw_measured_data/position", ...).
void flattenKinematics(const json& record, std::map<std::string, std::vector<double>>* out) {
  const json& element = record.at(0);
  for (const char* block : {"measured_data", "setpoint_data"}) {
    if (!element["arm"].contains(block)) continue;
    for (const auto& [key, fields] : element["arm"][block].items()) {
      for (const auto& [field, values] : fields.items()) {
        (*out)[key + "/" + field] = values.get<std::vector<double>>();
      }
    }
  }
  if (element.contains("jaw")) {
    for (const auto& [key, fields] : element["jaw"].items()) {
      for (const auto& [field, values] : fields.items()) {
        (*out)["jaw_" + key + "/" + field] = values.get<std::vector<double>>();
      }
    }
  }
}

}  // namespace

bool exportClipToHdf5(const std::string& clip_dir, const std::vector<StreamSpec>& streams,
                      std::string* error) {
  const fs::path clip(clip_dir);
  size_t frames = 0;
  while (fs::exists(clip / "time_syn" / (std::to_string(frames) + ".json"))) ++frames;
  const fs::path final_path = clip / "clip.h5";
  const fs::path tmp_path = clip / ".clip.h5.tmp";
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported through `error`
  {
    Hdf5File file(tmp_path.string());
    if (!file.ok()) {
      *error = "cannot create " + tmp_path.string();
      return false;
    }
    std::string meta;
    if (!readText(clip / "meta_data.json", &meta, error)) return false;
    bool ok = file.attribute("format", std::string(kFormat)) &&
              file.attribute("format_version", kFormatVersion) && file.attribute("meta_data", meta);
    // Images: one chunk per frame, written frame by frame (bounded memory).
    for (const StreamSpec& spec : streams) {
      if (!spec.camera_row || !ok) continue;
      const std::string dir = spec.camera_row->online_image_dir;
      hid_t dataset = -1;
      cv::Size size;
      for (size_t i = 0; i < frames && ok; ++i) {
        const fs::path png = clip / dir / (std::to_string(i) + ".png");
        const cv::Mat image = cv::imread(png.string(), cv::IMREAD_UNCHANGED);
        if (image.empty() || image.type() != CV_8UC3 || !image.isContinuous()) {
          *error = "cannot read " + png.string() + " as an 8-bit BGR image";
          ok = false;
          break;
        }
        const hsize_t h = static_cast<hsize_t>(image.rows), w = static_cast<hsize_t>(image.cols);
        if (i == 0) {
          size = image.size();
          dataset = file.create("/image/" + spec.id, H5T_NATIVE_UINT8, {frames, h, w, 3},
                                {1, h, w, 3});
          if (dataset < 0) {
            *error = "cannot create /image/" + spec.id;
            ok = false;
            break;
          }
        } else if (image.size() != size) {
          *error = png.string() + " differs in size from frame 0";
          ok = false;
          break;
        }
        Handle file_space{H5Dget_space(dataset), H5Sclose};
        const hsize_t start[4] = {i, 0, 0, 0};
        const hsize_t count[4] = {1, h, w, 3};
        H5Sselect_hyperslab(file_space.id, H5S_SELECT_SET, start, nullptr, count, nullptr);
        Handle memory_space{H5Screate_simple(4, count, nullptr), H5Sclose};
        ok = H5Dwrite(dataset, H5T_NATIVE_UINT8, memory_space.id, file_space.id, H5P_DEFAULT,
                      image.data) >= 0;
        if (!ok) *error = "cannot write frame " + std::to_string(i) + " of /image/" + spec.id;
      }
      if (dataset >= 0) H5Dclose(dataset);
    }
    if (!ok) return false;
    // Stamps, kinematics, contact: gathered over all frames, written once per dataset.
    std::map<std::string, std::vector<int64_t>> stamps;
    std::map<std::string, std::map<std::string, std::vector<double>>> kinematics;  // arm -> path
    std::map<std::string, std::map<std::string, size_t>> widths;
    std::map<std::string, std::vector<double>> frequency;
    std::map<std::string, std::vector<int8_t>> contact;
    std::vector<std::string> arms;
    for (const StreamSpec& spec : streams) {
      stamps[spec.file_stem].assign(frames, 0);
      if (spec.arm_row && std::find(arms.begin(), arms.end(), spec.arm) == arms.end()) {
        arms.push_back(spec.arm);
      }
    }
    for (size_t i = 0; i < frames; ++i) {
      const std::string name = std::to_string(i) + ".json";
      json time_syn;
      if (!readJson(clip / "time_syn" / name, &time_syn, error)) return false;
      for (const StreamSpec& spec : streams) {
        const json* stamp = nullptr;
        if (spec.camera_row && time_syn.contains(spec.camera_row->stamp_key)) {
          stamp = &time_syn[spec.camera_row->stamp_key];
        } else if (spec.arm_row) {
          const json::json_pointer pointer("/Kinematics_set_1/" + spec.arm + "/" +
                                           recorder::armBlockName(spec.arm_row->block) + "/" +
                                           spec.arm_row->stamp_key);
          if (time_syn.contains(pointer)) stamp = &time_syn[pointer];
        } else if (spec.kind == recorder::SampleKind::kContact &&
                   time_syn["contact_stamps"].contains(spec.arm)) {
          stamp = &time_syn["contact_stamps"][spec.arm];
        }
        if (stamp) stamps[spec.file_stem][i] = stampNs(*stamp);
      }
      for (const std::string& arm : arms) {
        json record;
        if (!readJson(clip / "kinematic" / arm / name, &record, error)) return false;
        std::map<std::string, std::vector<double>> flat;
        flattenKinematics(record, &flat);
        for (const auto& [path, values] : flat) {
          auto& width = widths[arm][path];
          if (i == 0) width = values.size();
          if (values.size() != width) {
            *error = "kinematic/" + arm + "/" + name + ": " + path + " has " +
                     std::to_string(values.size()) + " values, frame 0 had " + std::to_string(width);
            return false;
          }
          auto& column = kinematics[arm][path];
          column.insert(column.end(), values.begin(), values.end());
        }
        if (recorder::isPsm(arm)) {
          frequency[arm].push_back(record[0].value("measured_frequency", 0.0));
        }
      }
      json contact_record;
      if (!readJson(clip / "annotation" / "contact_detection" / name, &contact_record, error)) {
        return false;
      }
      for (const auto& [arm, value] : contact_record.items()) {
        contact[arm].resize(frames, 0);
        contact[arm][i] = static_cast<int8_t>(value.get<int>());
      }
    }
    for (const auto& [stem, values] : stamps) {
      ok = ok && file.write("/time_syn/" + stem, H5T_NATIVE_INT64, {frames}, values);
    }
    for (const auto& [arm, columns] : kinematics) {
      for (const auto& [path, values] : columns) {
        ok = ok && file.write("/kinematic/" + arm + "/" + path, H5T_NATIVE_DOUBLE,
                              {frames, widths[arm][path]}, values);
      }
    }
    for (const auto& [arm, values] : frequency) {
      ok = ok && file.write("/kinematic/" + arm + "/measured_frequency", H5T_NATIVE_DOUBLE,
                            {frames}, values);
    }
    for (const auto& [arm, values] : contact) {
      ok = ok && file.write("/annotation/contact_detection/" + arm, H5T_NATIVE_INT8, {frames}, values);
    }
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(clip / "camera_calibration", ec)) {
      std::string text;
      if (!readText(entry.path(), &text, error)) return false;
      ok = ok && file.writeString("/camera_calibration/" + entry.path().filename().string(), text);
    }
    if (!ok) {
      if (error->empty()) *error = "writing " + tmp_path.string() + " failed";
      return false;
    }
  }  // file closed
  std::error_code ec;
  fs::rename(tmp_path, final_path, ec);
  if (ec) {
    *error = "cannot rename " + tmp_path.string() + ": " + ec.message();
    return false;
  }
  return true;
}

}  // namespace online
}  // namespace surgsync
