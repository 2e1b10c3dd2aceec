#!/usr/bin/env bash
# tools/security/make_certs.sh keeps what it made and makes again what changed at its source:
#   - a second run over the same DIR keeps the CA, every key, certificate and signed document;
#   - when roles.txt grants an identity something else, that identity's permissions are signed
#     again (and name the new topic), the other identities' are kept;
#   - when governance.xml changes, the governance is signed again;
#   - every signed document verifies against the CA (openssl smime -verify).
# It runs a copy of tools/security in a temporary folder, so the repository's files are not touched.
#
#   make_certs_test.sh
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
command -v openssl >/dev/null || { echo "SKIP: openssl not found"; exit 77; }
work="$(mktemp -d /tmp/mimic-make-certs-test.XXXXXX)"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cp -r "$root/tools/security" "$work/security"
make="$work/security/make_certs.sh"
dir="$work/certs"

bash "$make" "$dir" >"$work/first.log" 2>&1 || fail "first run: $(cat "$work/first.log")"
[ -f "$dir/ca.cert.pem" ] && [ -f "$dir/governance.p7s" ] && [ -f "$dir/mimic-limiter/permissions.p7s" ] ||
  fail "the first run made no CA, governance or limiter permissions: $(ls -R "$dir")"
sums() { (cd "$dir" && find . -type f \( -name '*.pem' -o -name '*.p7s' \) | sort | xargs sha256sum); }
sums >"$work/before"

# the same sources: nothing is made again
bash "$make" "$dir" >"$work/second.log" 2>&1 || fail "second run: $(cat "$work/second.log")"
sums >"$work/after"
cmp -s "$work/before" "$work/after" || fail "a second run changed files: $(diff "$work/before" "$work/after")"

# the limiter is granted one more topic to publish
grep -q '^mimic-limiter ' "$work/security/roles.txt" || fail "roles.txt has no mimic-limiter line"
sed -i -E 's/^(mimic-limiter[[:space:]]+)([^[:space:]]+)/\1\2,mimic\/extra_topic/' "$work/security/roles.txt"
bash "$make" "$dir" >"$work/third.log" 2>&1 || fail "third run: $(cat "$work/third.log")"
grep -q "grants of mimic-limiter changed" "$work/third.log" || fail "the changed grant was not announced: $(cat "$work/third.log")"
grep -q "<topic>mimic/extra_topic</topic>" "$dir/mimic-limiter/permissions.xml" ||
  fail "the limiter's permissions lack the new topic"
sums >"$work/after"
changed="$(diff "$work/before" "$work/after" | grep '^>' | awk '{print $3}')"
[ "$changed" = "./mimic-limiter/permissions.p7s" ] || fail "expected only the limiter's permissions to change, got: $changed"

# the governance changes
sed -i 's/<\/dds>/<!-- changed --><\/dds>/' "$work/security/governance.xml"
bash "$make" "$dir" >"$work/fourth.log" 2>&1 || fail "fourth run: $(cat "$work/fourth.log")"
grep -q "governance.xml changed" "$work/fourth.log" || fail "the changed governance was not announced"
grep -q "<!-- changed -->" "$dir/governance.p7s" || fail "the governance was not signed again"

# every signed document verifies against the CA
for f in "$dir/governance.p7s" "$dir"/*/permissions.p7s; do
  openssl smime -verify -in "$f" -CAfile "$dir/ca.cert.pem" -out /dev/null 2>/dev/null || fail "$f does not verify"
done
echo "PASS: kept on a second run; the changed grant and governance signed again, all verify"
