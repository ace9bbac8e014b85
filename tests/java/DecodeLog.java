// Decodes every event of an LCM log with the class of asv_types.jar whose fingerprint matches
// (each class's static LCM_FINGERPRINT, found by reflection), the way lcm-spy does.
//
//   javac -cp lcm.jar:asv_types.jar -d OUT DecodeLog.java
//   java -cp OUT:lcm.jar:asv_types.jar DecodeLog LOG asv_types.jar
//
// Output, one line each:
//   TYPES n                                  classes found in the jar
//   MSG channel type field=value ...         the first message of each channel (int8 arrays as text)
//   COUNT type n                             decoded messages per type
//   UNDECODED n                              events no class decodes (unknown fingerprint or bad payload)
// Exit status 0, or 2 for bad arguments / unreadable files.
import java.io.EOFException;
import java.io.File;
import java.lang.reflect.Array;
import java.lang.reflect.Constructor;
import java.lang.reflect.Field;
import java.lang.reflect.Modifier;
import java.nio.charset.StandardCharsets;
import java.util.Enumeration;
import java.util.HashMap;
import java.util.HashSet;
import java.util.Map;
import java.util.Set;
import java.util.TreeMap;
import java.util.jar.JarEntry;
import java.util.jar.JarFile;

import lcm.logging.Log;

public class DecodeLog {
    static String value(Object v) {
        if (v == null) return "null";
        Class<?> c = v.getClass();
        if (!c.isArray()) return v.toString();
        if (c.getComponentType() == byte.class) {  // int8_t[]: NUL-padded text
            byte[] b = (byte[]) v;
            int n = 0;
            while (n < b.length && b[n] != 0) n++;
            return "\"" + new String(b, 0, n, StandardCharsets.UTF_8) + "\"";
        }
        StringBuilder sb = new StringBuilder("[");
        int len = Array.getLength(v);
        for (int i = 0; i < len; i++) {
            if (i > 0) sb.append(",");
            sb.append(value(Array.get(v, i)));
        }
        return sb.append("]").toString();
    }

    static String describe(Object o) {
        StringBuilder sb = new StringBuilder();
        for (Field f : o.getClass().getFields()) {
            if (Modifier.isStatic(f.getModifiers())) continue;
            try {
                Object v = f.get(o);
                String s = value(v);
                if (s.length() > 400) s = s.substring(0, 400) + "...";  // heights[64][64]
                sb.append(' ').append(f.getName()).append('=').append(s.replace(' ', '_'));
            } catch (IllegalAccessException e) {
                sb.append(' ').append(f.getName()).append("=?");
            }
        }
        return sb.toString();
    }

    public static void main(String[] args) throws Exception {
        if (args.length != 2) {
            System.err.println("usage: DecodeLog LOG TYPES.jar");
            System.exit(2);
        }
        // fingerprint -> constructor(byte[]) for every class of the jar with LCM_FINGERPRINT
        Map<Long, Constructor<?>> byFingerprint = new HashMap<>();
        try (JarFile jar = new JarFile(new File(args[1]))) {
            for (Enumeration<JarEntry> e = jar.entries(); e.hasMoreElements();) {
                String name = e.nextElement().getName();
                if (!name.endsWith(".class") || name.contains("$")) continue;
                String cls = name.substring(0, name.length() - 6).replace('/', '.');
                Class<?> c = Class.forName(cls);
                try {
                    long fp = c.getField("LCM_FINGERPRINT").getLong(null);
                    byFingerprint.put(fp, c.getConstructor(byte[].class));
                } catch (NoSuchFieldException | NoSuchMethodException ex) {
                    // not an LCM type
                }
            }
        }
        System.out.println("TYPES " + byFingerprint.size());

        Log log = new Log(args[0], "r");
        Map<String, Integer> counts = new TreeMap<>();
        Set<String> shown = new HashSet<>();
        int undecoded = 0;
        while (true) {
            Log.Event ev;
            try {
                ev = log.readNext();
            } catch (EOFException eof) {
                break;
            }
            byte[] d = ev.data;
            Object msg = null;
            if (d.length >= 8) {
                long fp = 0;
                for (int i = 0; i < 8; i++) fp = (fp << 8) | (d[i] & 0xFFL);
                Constructor<?> ctor = byFingerprint.get(fp);
                if (ctor != null) {
                    try {
                        msg = ctor.newInstance((Object) d);
                    } catch (Exception ex) {
                        msg = null;
                    }
                }
            }
            if (msg == null) {
                undecoded++;
                continue;
            }
            String type = msg.getClass().getName();
            counts.merge(type, 1, Integer::sum);
            if (shown.add(ev.channel)) System.out.println("MSG " + ev.channel + " " + type + describe(msg));
        }
        log.close();
        for (Map.Entry<String, Integer> e : counts.entrySet())
            System.out.println("COUNT " + e.getKey() + " " + e.getValue());
        System.out.println("UNDECODED " + undecoded);
    }
}
