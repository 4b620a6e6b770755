# LVI_SANITIZE=address: AddressSanitizer + UndefinedBehaviorSanitizer; thread: ThreadSanitizer.
# Applied to the whole build (our code, tests and examples) so that every frame is instrumented.
# UBSan's object-size check is left out: ASan already catches every access outside an object, and
# the check's code (one __builtin_object_size test per Eigen coefficient access) stops clang from
# inlining Eigen's accessors: 28x on a 3-vector kernel against ASan alone (docs/reliability.md,
# "Sanitizer flags").
if(LVI_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=object-size -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(LVI_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT LVI_SANITIZE STREQUAL "")
  message(FATAL_ERROR "LVI_SANITIZE must be '', 'address' or 'thread', not '${LVI_SANITIZE}'")
endif()
