damprig_test(damprig_validation_tests
  SOURCES validation_test.cpp
  DEPS damprig::validation damprig::scene damprig::gear damprig::analysis)
