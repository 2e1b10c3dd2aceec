#!/usr/bin/env bash
# Makes what a mimic set needs to run with DDS Security (Fast DDS's built-in PKI-DH authentication,
# Access-Permissions access control, AES-GCM-GMAC cryptography) in DIR, with the openssl CLI:
#
#   DIR/ca.key.pem, DIR/ca.cert.pem      the set's CA (identity CA and permissions CA; ECDSA P-256)
#   DIR/governance.p7s                   tools/security/governance.xml signed by the CA
#   DIR/<identity>/key.pem, cert.pem     the identity's private key and its certificate from the CA
#                                        (subject CN=<identity>)
#   DIR/<identity>/permissions.xml, .p7s what roles.txt grants the identity, signed by the CA
#
#   tools/security/make_certs.sh DIR [IDENTITY ...]
#
# Identities default to every line of tools/security/roles.txt; an identity not in roles.txt gets a
# certificate and permissions that grant nothing (a participant that may join but neither publish
# nor subscribe). What exists already is kept (the CA is made once); a missing piece is made, and a
# signed document whose source changed is made again: the governance when governance.xml differs
# from DIR's copy, an identity's permissions when roles.txt now grants it something else (each
# says so).
# A node finds its files by its participant name (mimic-plant, ...) under $MIMIC_SECURITY_DIR or its
# --secure DIR (nodes/participant.h). DIR holds private keys: keep it out of version control.
#
# Environment: MIMIC_CERT_DAYS (validity of new certificates, default 3650).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
die() { echo "make_certs: $*" >&2; exit 2; }
[ $# -ge 1 ] || die "usage: make_certs.sh DIR [IDENTITY ...]"
[ "$1" != "-h" ] && [ "$1" != "--help" ] || { sed -n '2,/^set /p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'; exit 0; }
command -v openssl >/dev/null || die "openssl not found (apt-get install openssl)"
dir="$1"; shift
days="${MIMIC_CERT_DAYS:-3650}"
[[ "$days" =~ ^[0-9]+$ ]] && [ "$days" -ge 1 ] || die "MIMIC_CERT_DAYS must be a positive whole number, got '$days'"
roles="$here/roles.txt"
[ -f "$roles" ] || die "$roles: missing"

# publish/subscribe lists of an identity from roles.txt ("-" for none; empty when not listed)
role_field() {  # role_field IDENTITY COLUMN(2|3)
  awk -v id="$1" -v col="$2" '!/^#/ && NF >= 3 && $1 == id { print $col; exit }' "$roles"
}
if [ $# -eq 0 ]; then
  mapfile -t identities < <(awk '!/^#/ && NF >= 3 { print $1 }' "$roles")
else
  identities=("$@")
fi
for id in "${identities[@]}"; do
  [[ "$id" =~ ^[A-Za-z0-9._-]+$ ]] || die "identity '$id': letters, digits, '.', '_' and '-' only"
done

umask 077
mkdir -p "$dir" || die "cannot create $dir"
dir="$(cd "$dir" && pwd)"

# the CA: self-signed, for identities and for the governance and permissions documents
if [ ! -f "$dir/ca.cert.pem" ] || [ ! -f "$dir/ca.key.pem" ]; then
  openssl ecparam -name prime256v1 -genkey -noout -out "$dir/ca.key.pem"
  openssl req -new -x509 -sha256 -key "$dir/ca.key.pem" -out "$dir/ca.cert.pem" -days "$days" \
    -subj "/O=mimic/CN=mimic CA" -addext "basicConstraints=critical,CA:true" \
    -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" 2>/dev/null || die "cannot make the CA in $dir"
  rm -f "$dir/governance.p7s"
  echo "make_certs: CA made in $dir"
fi

# sign FILE.xml into FILE.p7s with the CA (S/MIME, the text in clear: DDS Security 9.4.1.2)
sign() {
  openssl smime -sign -in "$1" -text -out "$2" -signer "$dir/ca.cert.pem" -inkey "$dir/ca.key.pem" \
    || die "cannot sign $1"
}
if [ -f "$dir/governance.p7s" ] && ! cmp -s "$here/governance.xml" "$dir/governance.xml"; then
  echo "make_certs: tools/security/governance.xml changed: signing it again"
  rm -f "$dir/governance.p7s"
fi
if [ ! -f "$dir/governance.p7s" ]; then
  cp "$here/governance.xml" "$dir/governance.xml"
  sign "$dir/governance.xml" "$dir/governance.p7s"
fi

# the <topic> elements of a comma-separated list, each with its ROS 2 name
topics_xml() {
  local t
  IFS=, read -r -a list <<<"$1"
  for t in "${list[@]}"; do
    printf '              <topic>%s</topic>\n              <topic>rt/%s</topic>\n' "$t" "$t"
  done
}

# permissions of one identity: its publish and subscribe grants, everything else denied
permissions_xml() {  # IDENTITY PUBLISH SUBSCRIBE
  local not_before not_after
  not_before="$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)"
  not_after="$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)"
  cat <<XML
<?xml version="1.0" encoding="UTF-8"?>
<!-- made by tools/security/make_certs.sh from tools/security/roles.txt -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$1">
      <subject_name>CN=$1,O=mimic</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>0</min><max>230</max></id_range>
        </domains>
XML
  if [ -n "$2" ] && [ "$2" != - ]; then
    printf '        <publish>\n          <topics>\n%s\n          </topics>\n        </publish>\n' "$(topics_xml "$2")"
  fi
  if [ -n "$3" ] && [ "$3" != - ]; then
    printf '        <subscribe>\n          <topics>\n%s\n          </topics>\n        </subscribe>\n' "$(topics_xml "$3")"
  fi
  cat <<XML
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
}

for id in "${identities[@]}"; do
  d="$dir/$id"
  mkdir -p "$d"
  if [ ! -f "$d/cert.pem" ] || [ ! -f "$d/key.pem" ]; then
    openssl ecparam -name prime256v1 -genkey -noout -out "$d/key.pem"
    openssl req -new -sha256 -key "$d/key.pem" -out "$d/cert.csr" -subj "/O=mimic/CN=$id" 2>/dev/null
    openssl x509 -req -sha256 -in "$d/cert.csr" -CA "$dir/ca.cert.pem" -CAkey "$dir/ca.key.pem" \
      -CAcreateserial -CAserial "$dir/ca.srl" -out "$d/cert.pem" -days "$days" 2>/dev/null \
      || die "cannot make the certificate of $id"
    rm -f "$d/cert.csr" "$d/permissions.p7s"
  fi
  # the grants as roles.txt has them now, against those signed (the validity dates aside)
  permissions_xml "$id" "$(role_field "$id" 2)" "$(role_field "$id" 3)" >"$d/permissions.new"
  if [ -f "$d/permissions.p7s" ] && [ -f "$d/permissions.xml" ] &&
     ! cmp -s <(grep -v '<not_' "$d/permissions.new") <(grep -v '<not_' "$d/permissions.xml"); then
    echo "make_certs: the grants of $id changed in roles.txt: signing its permissions again"
    rm -f "$d/permissions.p7s"
  fi
  if [ ! -f "$d/permissions.p7s" ]; then
    mv "$d/permissions.new" "$d/permissions.xml"
    sign "$d/permissions.xml" "$d/permissions.p7s"
  else
    rm -f "$d/permissions.new"
  fi
done
echo "make_certs: ${#identities[@]} identities in $dir"
