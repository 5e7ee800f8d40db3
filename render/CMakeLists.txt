# Headless videos: OSMesa (core profile) scene and overlays, FreeType text,
# H.264/MP4 through libavcodec/libavformat. Reads run folders only.
add_library(render
  run_recording.cpp
  gl_context.cpp
  text_atlas.cpp
  scene_renderer.cpp
  video_encoder.cpp
  frame_queue.cpp
  render_video.cpp)
target_include_directories(render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(render
  PUBLIC Eigen3::Eigen
  PRIVATE contract PkgConfig::OSMESA PkgConfig::LIBAV Freetype::Freetype yaml-cpp fmt::fmt nmpc_warnings)
