// A shared library that is not a law plugin: no hddservo_law_plugin_entry.
extern "C" __attribute__((visibility("default"))) int not_a_law_plugin() { return 1; }
