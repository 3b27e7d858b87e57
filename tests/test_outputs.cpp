// The built binary's figures: a figure that fails to draw is reported with
// its command and exit code 1.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using pfmc_test::Result;
using pfmc_test::scratch;
using pfmc_test::slurp;

namespace {

Result run(const std::string& args, const fs::path& dir) { return pfmc_test::run_pfmc(args, dir); }

const std::string kPaper = std::string(PFMC_SOURCE_DIR) + "/configs/paper.json";
const std::string kPlots = std::string(PFMC_SOURCE_DIR) + "/analysis/plots.py";

bool have_matplotlib() { return std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0; }

/// A 3-run, two-case campaign over the paper scenario, written to dir/c.json.
fs::path small_campaign(const fs::path& dir) {
  json c = json::parse(slurp(fs::path(PFMC_SOURCE_DIR) / "configs/campaign_paper.json"));
  c["scenario"] = json::parse(slurp(kPaper));
  c["runs"] = 3;
  const fs::path p = dir / "c.json";
  std::ofstream(p) << c.dump(2);
  return p;
}

}  // namespace

TEST(Figures, AFigureThatFailsToDrawIsReportedWithItsCommandAndExitsOne) {
  if (!have_matplotlib()) GTEST_SKIP() << "no /usr/bin/python3 with matplotlib";
  const fs::path d = scratch();
  ASSERT_EQ(run("campaign " + small_campaign(d).string() + " --no-figures --out " + (d / "camp").string(), d).code, 0);
  const std::string runs = slurp(d / "camp/runs.jsonl"), report = slurp(d / "camp/report.json");
  // A file where the figures folder should be: the script cannot save.
  std::ofstream(d / "camp/figures") << "not a folder";
  const Result r = run("report " + (d / "camp").string(), d);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("error: figures: `/usr/bin/python3 " + kPlots + " campaign " + (d / "camp").string() + "` exited with status 1"),
            std::string::npos)
      << r.err;
  // The records and the report are untouched by the failure (report.json is rebuilt with the same bytes).
  EXPECT_EQ(slurp(d / "camp/runs.jsonl"), runs);
  EXPECT_EQ(slurp(d / "camp/report.json"), report);
  // --no-figures skips them: exit 0.
  EXPECT_EQ(run("report " + (d / "camp").string() + " --no-figures", d).code, 0);
}
