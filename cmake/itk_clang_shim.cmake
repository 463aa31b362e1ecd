# Debian's ITK 5.2 headers accept only GCC (itk_compiler_detection.h was
# generated for it and stops with "Unsupported compiler" under clang). For the
# clang fuzz build (HORD_FUZZ) we generate a copy of that header that treats
# clang like the GCC 12 the library was built with, and force-include it
# (-include) in the sources that use ITK; its include guard then keeps the
# original out. Only compile-time feature macros change: the ABI is libstdc++'s
# in both compilers, so the clang objects link against the GCC-built ITK.
function(hord_itk_clang_shim out_var)
  set(dir ${CMAKE_BINARY_DIR}/itk-clang-shim)
  set(itk_dir "")
  foreach(d ${ITK_INCLUDE_DIRS})
    if(EXISTS ${d}/itk_compiler_detection.h)
      set(itk_dir ${d})
    endif()
  endforeach()
  if(NOT itk_dir)
    message(FATAL_ERROR "itk_compiler_detection.h not found in ${ITK_INCLUDE_DIRS}")
  endif()
  file(READ ${itk_dir}/compilers/ITK_COMPILER_INFO_GNU_CXX.h info)
  string(REPLACE "(__GNUC__ * 100 + __GNUC_MINOR__)" "(1200)" info "${info}")
  file(WRITE ${dir}/ITK_COMPILER_INFO_CLANG_AS_GNU_CXX.h "${info}")
  file(READ ${itk_dir}/itk_compiler_detection.h det)
  string(REPLACE "#  if ITK_COMPILER_IS_GNU\n" "#  if ITK_COMPILER_IS_GNU || ITK_COMPILER_IS_Clang\n" det "${det}")
  string(REPLACE "#    include \"compilers/ITK_COMPILER_INFO_GNU_CXX.h\""
                 "#    include \"${dir}/ITK_COMPILER_INFO_CLANG_AS_GNU_CXX.h\"" det "${det}")
  file(WRITE ${dir}/itk_compiler_detection_clang.h "${det}")
  set(${out_var} ${dir}/itk_compiler_detection_clang.h PARENT_SCOPE)
endfunction()
