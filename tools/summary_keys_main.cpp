// hddservo_summary_keys: the key list of summary.json (monitor/summary_record.hpp) in
// docs/summary_json.md. Prints it; --write PAGE replaces the page's generated block with it;
// --check PAGE exits 1 when the page's block is not the record's
// (tests/monitor/summary_record_test.cpp checks the same);
// --reread FILE prints a summary.json read back through the record (byte-equal to FILE when it
// matches).
#include <CLI/CLI.hpp>
#include <fstream>
#include <iostream>
#include <sstream>

#include "monitor/summary.hpp"
#include "monitor/summary_record.hpp"

int main(int argc, char** argv) {
  using namespace hddservo::monitor;
  CLI::App app{"summary.json's key list, generated from its record, for docs/summary_json.md"};
  std::string write_page, check_page, reread;
  app.add_option("--write", write_page,
                 "replace the generated key list in this page (e.g. docs/summary_json.md)");
  app.add_option("--check", check_page,
                 "exit 1 when this page's generated key list is not the record's");
  app.add_option("--reread", reread,
                 "print a summary.json read back through the record, as it would be written");
  CLI11_PARSE(app, argc, argv);
  if (!reread.empty()) {
    try {
      std::cout << summary_to_json(hddservo::monitor::read_summary(reread)).dump(2) << "\n";
      return 0;
    } catch (const std::exception& e) {
      std::cerr << e.what() << "\n";
      return 1;
    }
  }
  const std::string table = summary_key_table();
  const std::string page_path = write_page.empty() ? check_page : write_page;
  if (page_path.empty()) {
    std::cout << table;
    return 0;
  }
  std::ifstream in(page_path);
  if (!in) {
    std::cerr << page_path << ": cannot read\n";
    return 2;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  std::string page = ss.str();
  const size_t begin = page.find(kSummaryKeysBegin), end = page.find(kSummaryKeysEnd);
  if (begin == std::string::npos || end == std::string::npos || end < begin) {
    if (!check_page.empty()) {
      std::cerr << page_path << ": no generated key list (" << kSummaryKeysBegin << " ... "
                << kSummaryKeysEnd << ")\n";
      return 1;
    }
    page += "\n" + table;  // first time: the list goes at the end
  } else {
    size_t stop = end + std::string(kSummaryKeysEnd).size();
    if (stop < page.size() && page[stop] == '\n') ++stop;
    const std::string current = page.substr(begin, stop - begin);
    if (!check_page.empty()) {
      if (current == table) return 0;
      std::cerr << page_path
                << ": the key list is not summary.json's record's (regenerate: "
                   "hddservo_summary_keys --write "
                << page_path << ")\n";
      return 1;
    }
    page.replace(begin, stop - begin, table);
  }
  std::ofstream out(page_path);
  out << page;
  if (!out) {
    std::cerr << page_path << ": cannot write\n";
    return 2;
  }
  std::cout << "wrote the key list in " << page_path << "\n";
  return 0;
}
