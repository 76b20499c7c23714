// surgsync_png: every image, size and effort decodes through cv::imdecode (libpng) to the exact
// pixels; the SIMD and scalar kernels write the same bytes; the Huffman code lengths respect the
// deflate limit; smooth images compress. No timing here: bench/png_encode_bench.cpp times it.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "huffman.h"  // src/png: the length-limited code builder
#include "surgsync/png/fast_png.h"

namespace surgsync {
namespace png {
namespace {

enum class Pattern { kNoise, kFlat, kGradient, kScene };

const char* patternName(Pattern p) {
  switch (p) {
    case Pattern::kNoise: return "noise";
    case Pattern::kFlat: return "flat";
    case Pattern::kGradient: return "gradient";
    case Pattern::kScene: return "scene";
  }
  return "?";
}

// Like the camera simulator's frames: soft blotches with grain, dark vessels, flat tool shafts
// and marker discs, a black/white time-code stripe on top.
cv::Mat simulatorLikeScene(int width, int height, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat coarse(std::max(2, height / 24), std::max(2, width / 24), CV_32FC1);
  rng.fill(coarse, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::Mat shade;
  cv::resize(coarse, shade, cv::Size(width, height), 0, 0, cv::INTER_CUBIC);
  cv::Mat grain(height, width, CV_32FC1);
  rng.fill(grain, cv::RNG::UNIFORM, 0.0, 1.0);
  shade = 0.8 * shade + 0.2 * grain;
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float v = std::min(1.0f, std::max(0.0f, shade.at<float>(y, x)));
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(80 + 50 * v),
                                            static_cast<uchar>(70 + 50 * v),
                                            static_cast<uchar>(160 + 70 * v));
    }
  }
  const int t = std::max(1, width / 100);
  cv::line(image, {0, height / 4}, {width / 3, height / 2}, cv::Scalar(50, 50, 50), 2 * t);
  cv::circle(image, {width / 3, height / 2}, 3 * t, cv::Scalar(255, 255, 0), cv::FILLED);
  cv::line(image, {width / 2, 0}, {width / 2 + 5 * t, height / 3}, cv::Scalar(70, 60, 140), t,
           cv::LINE_AA);
  for (int x = 0; x < width; x += 8 * t) {
    cv::rectangle(image, cv::Rect(x, 0, 4 * t, std::max(1, height / 60)),
                  ((x / (8 * t)) % 3) ? cv::Scalar::all(255) : cv::Scalar::all(0), cv::FILLED);
  }
  return image;
}

cv::Mat makeImage(Pattern pattern, int width, int height) {
  cv::Mat image(height, width, CV_8UC3);
  switch (pattern) {
    case Pattern::kNoise:
      cv::RNG(width * 7919 + height).fill(image, cv::RNG::UNIFORM, 0, 256);
      break;
    case Pattern::kFlat:
      image.setTo(cv::Scalar(37, 180, 90));
      break;
    case Pattern::kGradient:
      for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
          image.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(x), static_cast<uchar>(y),
                                                static_cast<uchar>((x + 2 * y) / 3));
        }
      }
      break;
    case Pattern::kScene:
      image = simulatorLikeScene(width, height, 5);
      break;
  }
  return image;
}

std::vector<uint8_t> encode(const cv::Mat& bgr, int effort, bool simd = true) {
  FastPngEncoder encoder(simd);
  std::vector<uint8_t> png;
  std::string error;
  EXPECT_TRUE(encoder.encodeBgr(bgr.data, bgr.cols, bgr.rows, bgr.step[0], effort, &png, &error))
      << error;
  EXPECT_LE(png.size(), maxEncodedSize(bgr.cols, bgr.rows));
  return png;
}

// Decodes with libpng (through OpenCV) and reports the first differing pixel.
::testing::AssertionResult decodesTo(const std::vector<uint8_t>& png, const cv::Mat& expected) {
  const cv::Mat decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  if (decoded.empty()) return ::testing::AssertionFailure() << "cv::imdecode failed";
  if (decoded.type() != CV_8UC3 || decoded.size() != expected.size()) {
    return ::testing::AssertionFailure() << "decoded " << decoded.cols << "x" << decoded.rows
                                         << " type " << decoded.type();
  }
  cv::Mat diff;
  cv::compare(decoded.reshape(1), expected.reshape(1), diff, cv::CMP_NE);
  if (cv::countNonZero(diff) == 0) return ::testing::AssertionSuccess();
  cv::Point at;
  cv::minMaxLoc(diff, nullptr, nullptr, nullptr, &at);
  return ::testing::AssertionFailure() << "first difference at byte column " << at.x << ", row "
                                       << at.y;
}

TEST(FastPng, EveryPatternSizeAndEffortRoundTrips) {
  const std::vector<cv::Size> sizes = {{1, 1},     {2, 3},     {17, 5},     {33, 7},
                                       {1001, 3},  {5, 700},   {641, 481},  {640, 480},
                                       {1280, 720}, {1920, 1080}};
  for (const cv::Size& size : sizes) {
    for (Pattern pattern : {Pattern::kNoise, Pattern::kFlat, Pattern::kGradient, Pattern::kScene}) {
      const cv::Mat image = makeImage(pattern, size.width, size.height);
      for (int effort = kEffortStored; effort <= kEffortBest; ++effort) {
        SCOPED_TRACE(std::string(patternName(pattern)) + " " + std::to_string(size.width) + "x" +
                     std::to_string(size.height) + " effort " + std::to_string(effort));
        EXPECT_TRUE(decodesTo(encode(image, effort), image));
      }
    }
  }
}

TEST(FastPng, ScalarKernelsWriteTheSameBytes) {
  for (Pattern pattern : {Pattern::kNoise, Pattern::kGradient, Pattern::kScene}) {
    const cv::Mat image = makeImage(pattern, 643, 97);
    for (int effort = kEffortStored; effort <= kEffortBest; ++effort) {
      SCOPED_TRACE(std::string(patternName(pattern)) + " effort " + std::to_string(effort));
      const std::vector<uint8_t> scalar = encode(image, effort, false);
      EXPECT_TRUE(decodesTo(scalar, image));
      EXPECT_EQ(encode(image, effort, true), scalar);
    }
  }
}

TEST(FastPng, StridedRoiRoundTrips) {
  const cv::Mat big = makeImage(Pattern::kScene, 800, 300);
  const cv::Mat roi = big(cv::Rect(13, 7, 517, 211));  // step[0] = 2400 > 3 * 517
  ASSERT_FALSE(roi.isContinuous());
  for (int effort = kEffortStored; effort <= kEffortBest; ++effort) {
    SCOPED_TRACE("effort " + std::to_string(effort));
    EXPECT_TRUE(decodesTo(encode(roi, effort), roi.clone()));
  }
}

TEST(FastPng, RgbInputWritesTheBytesOfTheSameImageInBgr) {
  const cv::Mat big = makeImage(Pattern::kScene, 800, 300);
  for (const cv::Mat& bgr : {makeImage(Pattern::kNoise, 643, 97), makeImage(Pattern::kScene, 1, 1),
                             big(cv::Rect(13, 7, 517, 211))}) {  // the last strided
    cv::Mat rgb_big(bgr.rows + 2, bgr.cols + 5, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::Mat rgb = rgb_big(cv::Rect(3, 1, bgr.cols, bgr.rows));  // strided: rows read in place
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    FastPngEncoder encoder;
    for (int effort = kEffortStored; effort <= kEffortBest; ++effort) {
      SCOPED_TRACE(std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows) + " effort " +
                   std::to_string(effort));
      std::vector<uint8_t> png(maxEncodedSize(rgb.cols, rgb.rows));
      size_t size = 0;
      std::string error;
      ASSERT_TRUE(encoder.encodeRgbTo(rgb.data, rgb.cols, rgb.rows, rgb.step[0], effort, png.data(),
                                      &size, &error))
          << error;
      png.resize(size);
      EXPECT_EQ(png, encode(bgr, effort));
    }
  }
}

TEST(FastPng, ReusedEncoderHandlesChangingSizes) {
  FastPngEncoder encoder;
  for (const cv::Size& size : std::vector<cv::Size>{{300, 200}, {7, 3}, {1920, 40}, {3, 500}}) {
    const cv::Mat image = makeImage(Pattern::kScene, size.width, size.height);
    std::vector<uint8_t> png;
    std::string error;
    ASSERT_TRUE(encoder.encodeBgr(image.data, image.cols, image.rows, image.step[0], kEffortBest,
                                  &png, &error))
        << error;
    EXPECT_TRUE(decodesTo(png, image)) << size;
  }
}

// A mostly-zero row: one literal, long zero runs (matches), so a very skewed table.
TEST(FastPng, AllZeroButOneByteRoundTrips) {
  for (int width : {1, 3, 86, 87, 1000, 4099}) {
    cv::Mat image(2, width, CV_8UC3, cv::Scalar::all(0));
    image.at<cv::Vec3b>(1, width / 2)[1] = 200;
    for (int effort = kEffortStored; effort <= kEffortBest; ++effort) {
      SCOPED_TRACE("width " + std::to_string(width) + " effort " + std::to_string(effort));
      EXPECT_TRUE(decodesTo(encode(image, effort), image));
    }
  }
}

// One row whose bytes are 1..22 with Fibonacci frequencies: an unlimited Huffman code would be
// 21 bits deep, so the length limit must act. Effort 1 (Up filter, first row: the bytes as
// they are) counts a one-row image exactly.
TEST(FastPng, FibonacciFrequenciesNeedTheLengthLimit) {
  std::vector<uint8_t> bytes;
  uint64_t previous = 1, count = 1;
  for (int value = 1; value <= 22; ++value) {
    bytes.insert(bytes.end(), count, static_cast<uint8_t>(value));
    const uint64_t next = previous + count;
    previous = count;
    count = next;
  }
  while (bytes.size() % 3 != 0) bytes.push_back(1);
  const int width = static_cast<int>(bytes.size() / 3);
  const cv::Mat image = cv::Mat(1, width, CV_8UC3, bytes.data()).clone();
  for (int effort = kEffortFast; effort <= kEffortBest; ++effort) {
    const std::vector<uint8_t> png = encode(image, effort);
    EXPECT_TRUE(decodesTo(png, image)) << "effort " << effort;
    EXPECT_LT(png.size(), bytes.size() / 2) << "effort " << effort;  // Huffman-coded, not stored
  }
}

double ratio(const cv::Mat& image, int effort) {
  return static_cast<double>(image.total() * 3) / static_cast<double>(encode(image, effort).size());
}

TEST(FastPng, SmoothImagesCompress) {
  const cv::Mat scene = makeImage(Pattern::kScene, 1920, 1080);
  for (int effort = kEffortFast; effort <= kEffortBest; ++effort) {
    EXPECT_GE(ratio(scene, effort), 1.6) << "effort " << effort;
  }
  EXPECT_GT(ratio(scene, kEffortBest), ratio(scene, kEffortFast));
  EXPECT_NEAR(ratio(scene, kEffortStored), 1.0, 0.01);
  // Flat: rows of zero runs, a few bytes per row.
  EXPECT_GE(ratio(makeImage(Pattern::kFlat, 1920, 1080), kEffortFast), 100.0);
  // Noise cannot compress: the coder falls back to stored blocks, so barely above raw.
  EXPECT_GE(ratio(makeImage(Pattern::kNoise, 640, 480), kEffortBest), 0.99);
}

TEST(FastPng, BadArgumentsSayWhy) {
  const cv::Mat image = makeImage(Pattern::kGradient, 8, 4);
  FastPngEncoder encoder;
  std::vector<uint8_t> png;
  std::string error;
  auto fails = [&](const uint8_t* data, int w, int h, size_t stride, int effort) {
    error.clear();
    return !encoder.encodeBgr(data, w, h, stride, effort, &png, &error);
  };
  EXPECT_TRUE(fails(nullptr, 8, 4, 24, 1));
  EXPECT_NE(error.find("null"), std::string::npos) << error;
  EXPECT_TRUE(fails(image.data, 0, 4, 24, 1));
  EXPECT_NE(error.find("must be positive, got 0x4"), std::string::npos) << error;
  EXPECT_TRUE(fails(image.data, 8, 4, 23, 1));
  EXPECT_NE(error.find("stride 23 bytes is less than 3 * width = 24"), std::string::npos) << error;
  EXPECT_TRUE(fails(image.data, 8, 4, 24, 3));
  EXPECT_NE(error.find("effort must be 0..2, got 3"), std::string::npos) << error;
  EXPECT_TRUE(fails(image.data, 8, 4, 24, -1));
  EXPECT_EQ(maxEncodedSize(0, 5), 0u);
}

TEST(FastPng, CInterfaceEncodesAndReportsErrors) {
  // The buffer is malloc'ed at maxEncodedSize: under ASan this also checks that bound.
  uint8_t* out = nullptr;
  size_t size = 0;
  for (Pattern pattern : {Pattern::kScene, Pattern::kNoise}) {
    const cv::Mat image = makeImage(pattern, 641, 97);
    for (int effort = kEffortStored; effort <= kEffortBest; ++effort) {
      ASSERT_EQ(surgsync_png_encode_bgr(image.data, image.cols, image.rows, image.step[0], effort,
                                        &out, &size),
                0)
          << surgsync_png_last_error();
      EXPECT_STREQ(surgsync_png_last_error(), "");
      EXPECT_TRUE(decodesTo(std::vector<uint8_t>(out, out + size), image));
      surgsync_png_free(out);
    }
  }
  const cv::Mat image = makeImage(Pattern::kScene, 99, 41);
  EXPECT_EQ(surgsync_png_encode_bgr(image.data, image.cols, image.rows, 10, 2, &out, &size), -1);
  EXPECT_EQ(out, nullptr);
  EXPECT_NE(std::string(surgsync_png_last_error()).find("stride 10"), std::string::npos);

  // Into the caller's buffer: the bound is checked first.
  std::vector<uint8_t> dst(surgsync_png_max_encoded_size(image.cols, image.rows));
  ASSERT_EQ(surgsync_png_encode_bgr_into(image.data, image.cols, image.rows, image.step[0], 1,
                                         dst.data(), dst.size(), &size),
            0)
      << surgsync_png_last_error();
  dst.resize(size);
  EXPECT_TRUE(decodesTo(dst, image));
  EXPECT_EQ(surgsync_png_encode_bgr_into(image.data, image.cols, image.rows, image.step[0], 1,
                                         dst.data(), dst.size(), &size),
            -1);
  EXPECT_NE(std::string(surgsync_png_last_error()).find("surgsync_png_max_encoded_size"),
            std::string::npos);
}

// Kraft sum of the lengths, in units of 2^-max_bits; a complete code sums to 2^max_bits.
uint64_t kraft(const std::vector<uint8_t>& lengths, int max_bits) {
  uint64_t sum = 0;
  for (uint8_t len : lengths) {
    if (len > 0) sum += uint64_t{1} << (max_bits - len);
  }
  return sum;
}

TEST(FastPngHuffman, LengthLimitedCodesAreCompleteAndOptimal) {
  // Small cases with a known optimum: unlimited {1,1,2,4} -> {3,3,2,1}; limited to 2 bits ->
  // all 2.
  std::vector<uint8_t> lengths(4);
  const uint32_t small[4] = {1, 1, 2, 4};
  detail::buildLengthLimitedLengths(small, 4, 15, lengths.data());
  EXPECT_EQ(lengths, (std::vector<uint8_t>{3, 3, 2, 1}));
  detail::buildLengthLimitedLengths(small, 4, 2, lengths.data());
  EXPECT_EQ(lengths, (std::vector<uint8_t>{2, 2, 2, 2}));

  // Fibonacci frequencies: the deepest possible tree, cut to 14 and 7 bits.
  std::vector<uint32_t> fib(30);
  fib[0] = fib[1] = 1;
  for (size_t i = 2; i < fib.size(); ++i) fib[i] = fib[i - 1] + fib[i - 2];
  for (int max_bits : {7, 14, 15}) {
    lengths.assign(fib.size(), 0);
    detail::buildLengthLimitedLengths(fib.data(), static_cast<int>(fib.size()), max_bits,
                                      lengths.data());
    EXPECT_LE(*std::max_element(lengths.begin(), lengths.end()), max_bits);
    EXPECT_EQ(kraft(lengths, max_bits), uint64_t{1} << max_bits) << "max_bits " << max_bits;
    // Heavier symbols never get longer codes.
    for (size_t i = 1; i < fib.size(); ++i) EXPECT_LE(lengths[i], lengths[i - 1]);
  }

  // One used symbol or none: still a complete code of two 1-bit codes.
  std::vector<uint32_t> one(19, 0);
  one[5] = 10;
  lengths.assign(19, 0);
  detail::buildLengthLimitedLengths(one.data(), 19, 7, lengths.data());
  EXPECT_EQ(lengths[5], 1);
  EXPECT_EQ(kraft(lengths, 7), 128u);
}

}  // namespace
}  // namespace png
}  // namespace surgsync
