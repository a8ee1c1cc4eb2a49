# The wire protocol (common/): round trips, the documented hex examples, CRC, COBS and a hostile
# receiver diet (garbage, bit flips, truncation, overflow).
gaitlab_add_test(test_protocol LABEL unit
  SOURCES test_roundtrip.cpp test_doc_examples.cpp test_crc_cobs.cpp test_receiver.cpp
  LIBS gaitlab_common Boost::headers)

# Prints the schema hash, CRC seeds and hex example blocks that docs/protocol.md quotes.
add_executable(protocol_examples protocol_examples.cpp)
target_link_libraries(protocol_examples PRIVATE gaitlab_common)
# A developer's tool, not a product program: it stays beside the tests, out of build/bin.
set_target_properties(protocol_examples PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
