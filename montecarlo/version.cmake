# Writes the version header with the current git commit, at build time (not
# only at configure time), and only when it changed so nothing rebuilds needlessly.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${SRC}
  OUTPUT_VARIABLE PFMC_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT PFMC_GIT_COMMIT)
  set(PFMC_GIT_COMMIT "unknown")
endif()
execute_process(COMMAND git status --porcelain --untracked-files=no WORKING_DIRECTORY ${SRC}
  OUTPUT_VARIABLE PFMC_DIRTY OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(PFMC_DIRTY)
  string(APPEND PFMC_GIT_COMMIT "-dirty")
endif()
# The model hash: every source file under core/ and montecarlo/ (but this
# version machinery), in sorted order, names included.
file(GLOB_RECURSE PFMC_MODEL_FILES RELATIVE ${SRC} ${SRC}/core/* ${SRC}/montecarlo/*)
list(FILTER PFMC_MODEL_FILES EXCLUDE REGEX "version\\.(cmake|hpp\\.in)$")
list(SORT PFMC_MODEL_FILES)
set(PFMC_MODEL_TEXT "")
foreach(f IN LISTS PFMC_MODEL_FILES)
  file(READ ${SRC}/${f} PFMC_FILE_TEXT)
  string(APPEND PFMC_MODEL_TEXT "${f}\n${PFMC_FILE_TEXT}")
endforeach()
string(SHA256 PFMC_MODEL_HASH "${PFMC_MODEL_TEXT}")
string(SUBSTRING ${PFMC_MODEL_HASH} 0 16 PFMC_MODEL_HASH)
configure_file(${IN} ${OUT}.tmp @ONLY)
file(COPY_FILE ${OUT}.tmp ${OUT} ONLY_IF_DIFFERENT)
