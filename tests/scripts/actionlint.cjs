// Runs the actionlint of the npm package `actionlint` (actionlint compiled to WebAssembly)
// on workflow files: node actionlint.cjs PACKAGE_DIR FILE...; exit 1 and one line per
// finding if there is any.
const fs = require("fs");
const { createLinter } = require(process.argv[2]);
createLinter().then((lint) => {
  let bad = 0;
  for (const path of process.argv.slice(3)) {
    for (const r of lint(fs.readFileSync(path, "utf8"), path)) {
      console.log(`${r.file}:${r.line}:${r.column}: ${r.message} [${r.kind}]`);
      bad += 1;
    }
  }
  process.exit(bad ? 1 : 0);
});
