# surgsync_png: the fast PNG encoder of the clip writers (include/surgsync/png/fast_png.h).
# Shared, so that Python loads it with ctypes (src/surgsync/clip/png_codec.py finds
# libsurgsync_png.so on LD_LIBRARY_PATH, i.e. devel/lib or the install lib folder). No OpenCV.
find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h REQUIRED)  # Adler-32 and CRC-32 only
find_library(LIBDEFLATE_LIBRARY deflate REQUIRED)

add_library(surgsync_png SHARED
  src/png/deflate_block.cpp
  src/png/fast_png.cpp
  src/png/huffman.cpp
  src/png/png_filter.cpp
  src/png/png_filter_avx2.cpp)  # AVX2 through function attributes, picked at run time
target_include_directories(surgsync_png PRIVATE ${LIBDEFLATE_INCLUDE_DIR})
# The bit-level loops are the whole cost: -O3 whatever CMAKE_BUILD_TYPE says.
target_compile_options(surgsync_png PRIVATE -O3)
target_link_libraries(surgsync_png PRIVATE ${LIBDEFLATE_LIBRARY})

install(TARGETS surgsync_png
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # Round trips through cv::imdecode (libpng), so OpenCV here only; no master needed.
  catkin_add_gtest(test_fast_png test/gtest/test_fast_png.cpp)
  if(TARGET test_fast_png)
    target_include_directories(test_fast_png PRIVATE src/png)  # the Huffman builder's header
    target_link_libraries(test_fast_png surgsync_png ${OpenCV_LIBRARIES} GTest::gtest_main)
  endif()
endif()
