// The extension's activation, run in node without VS Code (which cannot be installed
// here): `vscode` is a stand-in that answers every API the real vscode-languageclient
// touches with something inert, and gives the extension its configured command. What
// is real: extension.js, vscode-languageclient from npm, and the `relbeh lsp` process
// it starts over stdio; the test passes when the client's initialize handshake with the
// server completes and the server's capabilities come back.
'use strict';
const test = require('node:test');
const assert = require('node:assert');
const Module = require('node:module');
const path = require('node:path');

const command = JSON.parse(process.env.RELBEH_LSP_COMMAND || '["relbeh", "lsp"]');
const asked = [];

// an object that is every API at once: callable, constructible, any property, a
// disposable, an event (a function taking a listener), a thenable-free value
function inert(name) {
  const f = function () {};
  return new Proxy(f, {
    get(_t, prop) {
      if (prop === 'then') return undefined; // not a promise
      if (prop === Symbol.iterator) return function* () {};
      if (prop === Symbol.toPrimitive) return () => name;
      if (prop === 'dispose') return () => {};
      if (prop === 'length') return 0;
      return inert(name + '.' + String(prop));
    },
    apply() { return inert(name + '()'); },
    construct() { return inert('new ' + name); },
  });
}

const vscode = new Proxy({}, {
  get(_t, prop) {
    if (prop === 'workspace') {
      return new Proxy({}, {
        get(_w, p) {
          if (p === 'getConfiguration') {
            return (section) => ({
              get: (key, dflt) => {
                asked.push(`${section}.${key}`);
                if (section === 'relbeh' && key === 'server.command') return command;
                return dflt;
              },
              has: () => false,
              inspect: () => undefined,
              update: async () => {},
            });
          }
          if (p === 'textDocuments' || p === 'workspaceFolders') return [];
          return inert('workspace.' + String(p));
        },
      });
    }
    if (prop === 'version') return '1.90.0';
    if (prop === 'env') return { appName: 'node', language: 'en', machineId: 'test', sessionId: 'test' };
    return inert(String(prop));
  },
});

const resolve = Module._resolveFilename;
Module._resolveFilename = function (request, ...rest) {
  if (request === 'vscode') return 'vscode';
  return resolve.call(this, request, ...rest);
};
require.cache.vscode = { id: 'vscode', filename: 'vscode', loaded: true, exports: vscode };

test('activate starts relbeh lsp and completes the initialize handshake', async () => {
  const ext = require(path.join(__dirname, '..', 'extension.js'));
  const context = { subscriptions: [] };
  await ext.activate(context);
  assert.ok(asked.includes('relbeh.server.command'));
  assert.strictEqual(context.subscriptions.length, 1);
  // the handshake with the real server is done: its name and what it offers came back
  const result = ext.languageClient().initializeResult;
  assert.strictEqual(result.serverInfo.name, 'relbeh');
  const caps = result.capabilities;
  for (const c of ['hoverProvider', 'completionProvider', 'definitionProvider',
                   'documentFormattingProvider', 'codeActionProvider']) {
    assert.ok(caps[c], c);
  }
  assert.strictEqual(caps.positionEncoding, 'utf-16');
  await ext.deactivate();
  assert.strictEqual(ext.languageClient().isRunning(), false);
});
