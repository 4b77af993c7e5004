// docs/your_own_law.md, "Your own law in ten minutes": every ```sh block, in order, in one bash
// with `set -euo pipefail`, from a scratch copy of the tree's top (config/, examples/, tools/
// linked; out/ its own) where ./servo dispatches to this build's tools as the real `servo` does
// after its build step (sim, loop, import-law, new-law; any other command fails the test). The
// blocks themselves check the exits they expect (2 for the refusals).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace {

namespace fs = std::filesystem;
const std::string kSrc = HDD_SOURCE_DIR;
const std::string kBin = HDD_BINARY_DIR;

std::vector<std::string> shell_blocks(const std::string& markdown) {
  std::vector<std::string> blocks;
  std::istringstream in(markdown);
  std::string line, block;
  bool inside = false;
  while (std::getline(in, line)) {
    if (!inside && line == "```sh") {
      inside = true;
      block.clear();
    } else if (inside && line == "```") {
      inside = false;
      blocks.push_back(block);
    } else if (inside) {
      block += line + "\n";
    }
  }
  return blocks;
}

TEST(YourOwnLawTutorial, EveryShellBlockRuns) {
  std::ifstream doc(kSrc + "/docs/your_own_law.md");
  ASSERT_TRUE(doc) << "docs/your_own_law.md";
  const std::string text((std::istreambuf_iterator<char>(doc)), std::istreambuf_iterator<char>());
  const std::vector<std::string> blocks = shell_blocks(text);
  ASSERT_GE(blocks.size(), 7u);

  const fs::path top =
      fs::temp_directory_path() / ("hddservo_tutorial_" + std::to_string(::getpid()));
  fs::remove_all(top);
  fs::create_directories(top);
  for (const char* d : {"config", "examples", "tools", "controller", "common"})
    fs::create_directory_symlink(fs::path(kSrc) / d, top / d);
  {
    std::ofstream shim(top / "servo");
    shim << "#!/usr/bin/env bash\n"
            "# the real servo's dispatch, its build step done by the test's build\n"
            "cmd=\"$1\"; shift\n"
            "case \"$cmd\" in\n"
            "  sim) exec "
         << kBin
         << "/tools/hddservo_sim \"$@\" ;;\n"
            "  loop) exec "
         << kBin
         << "/tools/hddservo_loop \"$@\" ;;\n"
            "  import-law) exec "
         << kBin
         << "/tools/hddservo_import_law \"$@\" ;;\n"
            "  new-law) exec "
         << kSrc
         << "/tools/new_law \"$@\" ;;\n"
            "  *) echo \"tutorial test: ./servo $cmd is not covered\" >&2; exit 99 ;;\n"
            "esac\n";
  }
  fs::permissions(top / "servo", fs::perms::owner_all);
  std::string script = "set -euo pipefail\ncd " + top.string() + "\n";
  for (size_t i = 0; i < blocks.size(); ++i)
    script += "echo '--- tutorial block " + std::to_string(i + 1) + "'\n" + blocks[i];
  std::ofstream(top / "tutorial.sh") << script;
  const std::string log = (top / "tutorial.log").string();
  const int status =
      std::system(("bash " + (top / "tutorial.sh").string() + " > " + log + " 2>&1").c_str());
  std::ifstream in(log);
  const std::string output((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << output.substr(output.size() > 6000 ? output.size() - 6000 : 0);
  EXPECT_NE(output.find("--- tutorial block " + std::to_string(blocks.size())), std::string::npos);
  // The three laws ran and passed their scenario.
  for (const char* run : {"sim_ss", "sim_imported", "sim_my_law"}) {
    std::ifstream summary(top / "out" / "my_laws" / run / "summary.json");
    ASSERT_TRUE(summary) << run;
    const std::string s((std::istreambuf_iterator<char>(summary)),
                        std::istreambuf_iterator<char>());
    EXPECT_NE(s.find("\"passed\": true"), std::string::npos) << run;
  }
  EXPECT_TRUE(fs::exists(top / "out" / "my_laws" / "loop_ss" / "loop.json"));
  fs::remove_all(top);
}

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// servo new-law refuses a name that is not a lower-case C identifier and a folder that exists, exit
// 2, writing nothing; a good name gets the six files, the class named after it.
TEST(NewLaw, RefusesABadNameAndAnExistingFolder) {
  const fs::path dir =
      fs::temp_directory_path() / ("hddservo_new_law_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string tool = kSrc + "/tools/new_law";
  EXPECT_EQ(run(tool + " My-Law --dir " + (dir / "bad").string() + " 2>/dev/null"), 2);
  EXPECT_FALSE(fs::exists(dir / "bad"));
  EXPECT_EQ(run(tool + " lead_lag --dir " + (dir / "lead_lag").string() + " >/dev/null"), 0);
  for (const char* f : {"CMakeLists.txt", "lead_lag.hpp", "lead_lag.cpp", "lead_lag_test.cpp",
                        "lead_lag.yaml", "lead_lag_scenario.yaml"})
    EXPECT_TRUE(fs::exists(dir / "lead_lag" / f)) << f;
  std::ifstream cpp(dir / "lead_lag" / "lead_lag.cpp");
  const std::string text((std::istreambuf_iterator<char>(cpp)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"LeadLag::configure: not implemented\""), std::string::npos) << text;
  EXPECT_NE(text.find("HDDSERVO_LAW_PLUGIN(LeadLag, \"lead_lag\")"), std::string::npos) << text;
  EXPECT_EQ(run(tool + " lead_lag --dir " + (dir / "lead_lag").string() + " 2>/dev/null"),
            2);  // exists
  fs::remove_all(dir);
}

}  // namespace
