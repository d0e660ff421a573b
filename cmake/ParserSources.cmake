# The code that reads untrusted bytes (images, COLMAP models, map files, hloc files, label
# maps, parameters) and what it links against. The fuzz targets and the sanitizer subset
# build just these; files are found by name so that moving one between folders is harmless.
set(OBSCURA_PARSER_SOURCE_NAMES
  atomic_file.cc atomic_folder.cc output_path.cc params.cc sha256.cc base64.cc random.cc resources.cc shard.cc
  parallel.cc subprocess.cc
  image_codec.cc jpeg_codec.cc png_pbm_codec.cc image_files.cc colmap_model.cc colmap_text.cc colmap_binary.cc pose_file.cc hdf5_io.cc hloc_h5.cc label_map_codec.cc sqlite_database.cc blob.cc
  camera.cc rigid3d.cc features.cc
  limits.cc privacy_guard.cc service_error.cc
  map_database.cc)
set(OBSCURA_PARSER_TEST_NAMES
  atomic_file_test.cc util_test.cc subprocess_test.cc
  image_codec_test.cc image_files_test.cc colmap_model_test.cc colmap_model_names_test.cc pose_file_test.cc
  hloc_h5_test.cc label_map_codec_test.cc sqlite_database_test.cc
  limits_test.cc service_error_test.cc map_database_test.cc)

# The files under src/obscura whose names are in the list `names`.
function(obscura_files_named out_var)
  file(GLOB_RECURSE candidates CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/src/obscura/*.cc")
  set(found)
  foreach(candidate ${candidates})
    get_filename_component(name "${candidate}" NAME)
    if(name IN_LIST ARGN AND NOT candidate MATCHES "/testing/")
      list(APPEND found "${candidate}")
    endif()
  endforeach()
  set(${out_var} ${found} PARENT_SCOPE)
endfunction()
