#!/usr/bin/env bash
# An SROS2 keystore made with openssl alone, laid out as `ros2 security create_keystore` and
# `ros2 security create_enclave` lay it out, for machines without ros2cli (this one, CI).
# On the robot, prefer the real tool; the enclave names and permissions below are what the
# suite needs either way (README, "Security").
#
#   scripts/sros2_keystore.sh keystore DIR
#       DIR/public/ca.cert.pem (identity_ca.cert.pem and permissions_ca.cert.pem link to it),
#       DIR/private/ca.key.pem, DIR/enclaves/governance.{xml,p7s}: one self-signed ECDSA P-256
#       CA; the governance of sros2's default: no unauthenticated participants, join access
#       control, discovery and liveliness encrypted, RTPS messages signed, every topic with
#       read and write access control and its submessages (metadata_protection_kind)
#       encrypted, which encrypts the serialized data inside them too.
#       One difference: data_protection_kind is NONE, not ENCRYPT. With ENCRYPT, RustDDS
#       0.15.1 fails to decode the payloads of reliable writers (AES-GCM verification,
#       rtps/message_receiver.rs:721, "ring ... Unspecified"): no reliable topic, service or
#       action works. The payload is still encrypted on the wire, inside the encrypted
#       submessage; what is lost is the second, end-to-end layer that matters only when
#       data passes through an untrusted relay or persistence service (none here).
#   scripts/sros2_keystore.sh enclave DIR NAME [--deny-publish 'GLOB ...'] [--deny-subscribe 'GLOB ...']
#       DIR/enclaves/NAME/: key.pem (unencrypted, as sros2 writes it), cert.pem (subject
#       CN=NAME, signed by the CA), the CA certificates, governance.p7s, permissions.{xml,p7s}.
#       Permissions: the DDS topics matching a --deny glob (DDS names: rt/<topic>,
#       rq/<service>Request, rr/<service>Reply) are denied, everything else in domains 0..232
#       is allowed.
#   scripts/sros2_keystore.sh suite DIR
#       The keystore and an enclave for each node of the suite and for an operator, with
#       least privilege where it matters: only /hsr_handover/dmp_executor may command the
#       arm and gripper, only /hsr_handover/handover_policy may publish plans.
set -euo pipefail

days=3650
arm_topics='rt/arm_trajectory_controller/* rt/gripper_controller/* rt/omni_base_controller/* rq/arm_trajectory_controller/* rq/gripper_controller/* rq/omni_base_controller/*'
plan_topics='rt/handover/plan'

die() { echo "sros2_keystore.sh: $*" >&2; exit 2; }

sign() { # FILE.xml -> FILE.p7s, S/MIME signed by the CA (as sros2 signs)
    openssl smime -sign -text -in "$1" -out "${1%.xml}.p7s" \
        -signer "$ks/public/ca.cert.pem" -inkey "$ks/private/ca.key.pem"
}

keystore() {
    mkdir -p "$ks/public" "$ks/private" "$ks/enclaves"
    if [ ! -f "$ks/private/ca.key.pem" ]; then
        openssl ecparam -name prime256v1 -genkey -noout -out "$ks/private/ca.key.pem.tmp"
        openssl pkcs8 -topk8 -nocrypt -in "$ks/private/ca.key.pem.tmp" -out "$ks/private/ca.key.pem"
        rm "$ks/private/ca.key.pem.tmp"
        openssl req -x509 -new -key "$ks/private/ca.key.pem" -sha256 -days "$days" \
            -subj "/CN=sros2CA" -out "$ks/public/ca.cert.pem"
    fi
    for k in identity_ca permissions_ca; do
        ln -sf ca.cert.pem "$ks/public/$k.cert.pem"
        ln -sf ca.key.pem "$ks/private/$k.key.pem"
    done
    cat > "$ks/enclaves/governance.xml" <<'EOF'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range>
          <min>0</min>
          <max>232</max>
        </id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
    sign "$ks/enclaves/governance.xml"
}

topics_xml() { # GLOB... -> <topic> elements
    local t
    for t in "$@"; do printf '            <topic>%s</topic>\n' "$t"; done
}

enclave() { # NAME DENY_PUBLISH DENY_SUBSCRIBE
    local name=$1 deny_pub=$2 deny_sub=$3
    case "$name" in
        /*) ;;
        *) die "enclave names are absolute (/hsr_handover/dmp_executor), not $name" ;;
    esac
    [ -f "$ks/enclaves/governance.p7s" ] || die "no keystore at $ks (run: $0 keystore $ks)"
    local d="$ks/enclaves/${name#/}"
    mkdir -p "$d"
    openssl ecparam -name prime256v1 -genkey -noout -out "$d/key.pem.tmp"
    openssl pkcs8 -topk8 -nocrypt -in "$d/key.pem.tmp" -out "$d/key.pem"
    rm "$d/key.pem.tmp"
    # '/' separates RDNs in -subj: escape the enclave name's slashes
    openssl req -new -key "$d/key.pem" -subj "/CN=${name//\//\\/}" -out "$d/req.pem"
    openssl x509 -req -in "$d/req.pem" -CA "$ks/public/ca.cert.pem" \
        -CAkey "$ks/private/ca.key.pem" -CAcreateserial -sha256 -days "$days" \
        -out "$d/cert.pem" 2> /dev/null
    rm -f "$d/req.pem" "$ks/public/ca.cert.srl"
    cp "$ks/public/ca.cert.pem" "$d/identity_ca.cert.pem"
    cp "$ks/public/ca.cert.pem" "$d/permissions_ca.cert.pem"
    cp "$ks/enclaves/governance.p7s" "$d/governance.p7s"
    local now later deny=''
    now=$(date -u +%Y-%m-%dT%H:%M:%S)
    later=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
    if [ -n "$deny_pub$deny_sub" ]; then
        deny="      <deny_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>"
        local kind globs
        for kind in publish subscribe; do
            globs=$deny_pub
            [ "$kind" = subscribe ] && globs=$deny_sub
            [ -n "$globs" ] || continue
            # shellcheck disable=SC2086  # a list of globs
            deny+="
        <$kind>
          <topics>
$(topics_xml $globs)
          </topics>
        </$kind>"
        done
        deny+="
      </deny_rule>"
    fi
    cat > "$d/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>CN=$name</subject_name>
      <validity>
        <not_before>$now</not_before>
        <not_after>$later</not_after>
      </validity>
$deny
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish>
          <topics>
            <topic>*</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>*</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
    sign "$d/permissions.xml"
}

cmd=${1:-}
ks=${2:-}
[ -n "$cmd" ] && [ -n "$ks" ] || die "usage: $0 keystore|enclave|suite DIR [NAME [--deny-publish GLOBS] [--deny-subscribe GLOBS]]"
command -v openssl > /dev/null || die "needs openssl"
case "$cmd" in
    keystore) keystore ;;
    enclave)
        name=${3:-}
        [ -n "$name" ] || die "enclave needs a NAME"
        shift 3
        deny_pub='' deny_sub=''
        while [ $# -gt 0 ]; do
            case "$1" in
                --deny-publish) deny_pub=${2:?}; shift 2 ;;
                --deny-subscribe) deny_sub=${2:?}; shift 2 ;;
                *) die "unknown option $1" ;;
            esac
        done
        enclave "$name" "$deny_pub" "$deny_sub"
        ;;
    suite)
        keystore
        enclave /hsr_handover/fake_hsr "$plan_topics" ''
        enclave /hsr_handover/dmp_executor "$plan_topics" ''
        enclave /hsr_handover/handover_policy "$arm_topics" ''
        enclave /hsr_handover/context_estimator "$arm_topics $plan_topics" ''
        enclave /hsr_handover/operator "$arm_topics $plan_topics" ''
        ;;
    *) die "unknown command $cmd" ;;
esac
